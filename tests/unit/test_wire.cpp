// The wire-layout check in front of the generated LCM decoders (bus/include/mocart/wire.hpp): every layout agrees
// with its .lcm file and with lcm-gen's encoder; the hostile messages found by fuzzing are rejected with a reason and
// without allocating what they claim; valid messages, even large ones, are accepted.
#include "alloc_probe.hpp"
#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/wire.hpp"

#include <mocart/cart_session_t.hpp>
#include <mocart/estimator_ack_t.hpp>
#include <mocart/log_metadata_t.hpp>
#include <mocart/log_source_t.hpp>
#include <mocart/raw_bytes_t.hpp>
#include <mocart/recorder_status_t.hpp>
#include <mocart/session_info_t.hpp>
#include <mocart/status_t.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>
#include <variant>

using namespace mocart;
using mocart::test::largestAllocation;
using mocart::test::resetLargestAllocation;

namespace {

constexpr size_t kSmallAlloc = 64 * 1024;  // hostile input may make the check build a reason string, not more

void put32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + static_cast<size_t>(i)] = static_cast<uint8_t>(v >> (24 - 8 * i));
}

marker_t marker(const std::string& label, int32_t id) {
  marker_t m;
  m.label = label;
  m.id = id;
  m.x_m = 0.1 * id;
  m.y_m = -0.2;
  m.z_m = 0.01;
  m.visible = true;
  m.residual_m = 0.0003f;
  return m;
}

mocap_frame_t frame(const std::vector<marker_t>& ms) {
  mocap_frame_t f;
  f.utime = 1700000000000000;
  f.seq = 7;
  f.frame_number = 70;
  f.device_utime = 123;
  f.recv_utime = 1700000000000100;
  f.markers = ms;
  f.num_markers = static_cast<int32_t>(ms.size());
  return f;
}

// One populated message of every type (variable parts non-empty, so every field is exercised).
template <class T>
T sample();
template <>
encoders_t sample() {
  encoders_t m{};
  m.utime = 1, m.seq = 2, m.device_utime = 3, m.recv_utime = 4, m.left_count = -5, m.right_count = 6, m.flags = 4;
  return m;
}
template <>
gyro_t sample() {
  gyro_t m{};
  m.utime = 1, m.seq = 2, m.yaw_rate_radps = 0.1, m.delta_angle_rad = 0.001, m.dt_s = 0.01, m.valid = true;
  m.temperature_c = 25.5f;
  return m;
}
template <>
marker_t sample() {
  return marker("L_HEEL", 3);
}
template <>
mocap_frame_t sample() {
  return frame({marker("L_HEEL", 0), marker("", 1), marker("R_TOE", 2)});
}
template <>
cart_pose_t sample() {
  cart_pose_t m{};
  m.utime = 5, m.seq = 6, m.method = 4, m.x_m = 1, m.y_m = 2, m.yaw_rad = 0.5;
  for (int i = 0; i < 9; ++i) m.covariance[i] = i;
  m.valid = true;
  return m;
}
template <>
markers_world_t sample() {
  markers_world_t m{};
  m.utime = 5, m.seq = 1, m.frame_number = 9, m.method = 4;
  m.markers = {marker("A", 0), marker("BB", 1)};
  m.num_markers = 2;
  return m;
}
template <>
ground_truth_t sample() {
  ground_truth_t m{};
  m.utime = 5, m.stance = 2;
  m.markers = {marker("A", 0)};
  m.num_markers = 1;
  return m;
}
template <>
session_info_t sample() {
  session_info_t m{};
  m.utime = 1, m.scenario = "rectangle_cw", m.seed = 42, m.path_kind = "rectangle", m.direction = 1;
  m.path_length_m = 110, m.closed = true, m.speed_factor = 2, m.start_utime = 1;
  return m;
}
template <>
cart_session_t sample() {
  cart_session_t m{};
  m.utime = 1, m.cart = "cart", m.session_id = "20261215-031502", m.start_utime = 2, m.state = "running";
  return m;
}
template <>
status_t sample() {
  status_t m{};
  m.utime = 1, m.process = "mocart-gyro", m.host = "cart1", m.pid = 77, m.state = "running";
  m.counter_names = {"late_gyro", "x"};
  m.counter_values = {3, 4};
  m.num_counters = 2;
  return m;
}
template <>
estimator_ack_t sample() {
  estimator_ack_t m{};
  m.utime = 1, m.channel = "GYRO", m.seq = 2, m.handled = 3;
  return m;
}
template <>
raw_bytes_t sample() {
  raw_bytes_t m{};
  m.utime = 1, m.seq = 2, m.source = "/dev/mocart-gyro kvh_format_a";
  m.data = {0xFE, 0x81, 0xFF, 0x55, 0};
  m.num_bytes = 5;
  return m;
}

// Every valid message passes; every proper prefix, and the message with a byte appended, is rejected.
template <class T>
void validAndEveryTruncationRejected() {
  const std::vector<uint8_t> b = encode(sample<T>());
  SCOPED_TRACE(wire::layoutOf<T>().name);
  EXPECT_EQ(wire::check<T>(b.data(), b.size()), std::nullopt);
  ASSERT_TRUE(decode<T>(b.data(), b.size()));
  EXPECT_EQ(encode(*decode<T>(b.data(), b.size())), b);
  // The empty variant (no markers, empty strings) too.
  const std::vector<uint8_t> e = encode(T{});
  if (!e.empty()) {  // T{} leaves the count fields 0, strings empty
    EXPECT_EQ(wire::check<T>(e.data(), e.size()), std::nullopt);
  }
  for (size_t n = 0; n < b.size(); ++n) {
    resetLargestAllocation();
    std::string why;
    EXPECT_FALSE(decode<T>(b.data(), n, &why)) << n;
    EXPECT_FALSE(why.empty());
    EXPECT_LT(largestAllocation(), kSmallAlloc) << n;
  }
  std::vector<uint8_t> longer = b;
  longer.push_back(0);
  const auto r = wire::check<T>(longer.data(), longer.size());
  ASSERT_TRUE(r);
  EXPECT_NE(r->find("1 bytes after the last field"), std::string::npos) << *r;
}

// The .lcm declarations of one struct: (type, name, dimension or "").
struct Decl {
  std::string type, name, dim;
};
std::map<std::string, std::vector<Decl>> readLcmFiles(const std::string& dir) {
  std::map<std::string, std::vector<Decl>> out;
  const std::regex field(R"(^\s*([A-Za-z_][\w.]*)\s+([A-Za-z_]\w*)\s*(\[\s*(\w+)\s*\])?\s*;)");
  const std::regex head(R"(^\s*struct\s+(\w+))");
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".lcm") continue;
    std::ifstream in(e.path());
    std::string line, current;
    while (std::getline(in, line)) {
      line = line.substr(0, line.find("//"));
      std::smatch m;
      if (std::regex_search(line, m, head))
        current = m[1];
      else if (!current.empty() && std::regex_search(line, m, field) && m[1] != "const")
        out[current].push_back({m[1], m[2], m[4]});
    }
  }
  return out;
}
std::string kindName(const wire::Field& f) {
  switch (f.kind) {
    case wire::Kind::kI8: return "int8_t";
    case wire::Kind::kI16: return "int16_t";
    case wire::Kind::kI32: return "int32_t";
    case wire::Kind::kI64: return "int64_t";
    case wire::Kind::kF32: return "float";
    case wire::Kind::kF64: return "double";
    case wire::Kind::kBool: return "boolean";
    case wire::Kind::kByte: return "byte";
    case wire::Kind::kString: return "string";
    case wire::Kind::kStruct: return f.nested->name;
  }
  return "?";
}

}  // namespace

TEST(Wire, EveryLayoutMatchesItsLcmFile) {
  const auto decls = readLcmFiles(std::string(MOCART_SOURCE_DIR) + "/lcmtypes/mocart");
  ASSERT_GE(decls.size(), 11u);
  for (const auto& [type, fields] : decls) {
    SCOPED_TRACE(type);
    const wire::Layout* l = wire::layoutByName(type);
    ASSERT_NE(l, nullptr) << "no wire layout for lcmtypes/mocart/" << type << ".lcm: add it to bus/src/wire.cpp";
    ASSERT_EQ(l->fields.size(), fields.size());
    for (size_t i = 0; i < fields.size(); ++i) {
      const wire::Field& f = l->fields[i];
      EXPECT_EQ(f.name, fields[i].name);
      EXPECT_EQ(kindName(f), fields[i].type) << f.name;
      if (fields[i].dim.empty()) {
        EXPECT_EQ(f.count_field, -1) << f.name;
        EXPECT_EQ(f.fixed_count, 1) << f.name;
      } else if (std::isdigit(static_cast<unsigned char>(fields[i].dim[0]))) {
        EXPECT_EQ(f.fixed_count, std::stoi(fields[i].dim)) << f.name;
      } else {
        ASSERT_GE(f.count_field, 0) << f.name;
        EXPECT_EQ(l->fields[static_cast<size_t>(f.count_field)].name, fields[i].dim) << f.name;
        EXPECT_GT(l->fields[static_cast<size_t>(f.count_field)].max_count, 0) << f.name;
      }
    }
  }
  EXPECT_EQ(wire::allLayouts().size(), decls.size()) << "a layout without an .lcm file";
}

TEST(Wire, ValidMessagesPassAndEveryTruncationIsRejected) {
  validAndEveryTruncationRejected<encoders_t>();
  validAndEveryTruncationRejected<gyro_t>();
  validAndEveryTruncationRejected<marker_t>();
  validAndEveryTruncationRejected<mocap_frame_t>();
  validAndEveryTruncationRejected<cart_pose_t>();
  validAndEveryTruncationRejected<markers_world_t>();
  validAndEveryTruncationRejected<ground_truth_t>();
  validAndEveryTruncationRejected<session_info_t>();
  validAndEveryTruncationRejected<cart_session_t>();
  validAndEveryTruncationRejected<status_t>();
  validAndEveryTruncationRejected<estimator_ack_t>();
  validAndEveryTruncationRejected<raw_bytes_t>();
}

TEST(Wire, WrongFingerprintIsRejected) {
  const auto b = encode(sample<encoders_t>());
  const auto r = wire::check<gyro_t>(b.data(), b.size());
  ASSERT_TRUE(r);
  EXPECT_EQ(*r, "gyro_t: wrong fingerprint (another type, or not an LCM message)");
}

// The 96-byte MOCAP message of the first fuzzing probe: one marker "L_HEEL", label length at byte 52.
TEST(Wire, LabelLengthInt32MinIsRejectedWithoutReadingOrAllocating) {
  std::vector<uint8_t> b = encode(frame({marker("L_HEEL", 0)}));
  ASSERT_EQ(b.size(), 96u);
  put32(b, 52, 0x80000000u);
  resetLargestAllocation();
  std::string why;
  EXPECT_FALSE(decode<mocap_frame_t>(b.data(), b.size(), &why));
  EXPECT_EQ(why,
            "mocap_frame_t: string 'markers[0].label' length -2147483648 at byte 52 (LCM counts the NUL: at "
            "least 1)");
  EXPECT_LT(largestAllocation(), kSmallAlloc);
}

TEST(Wire, LabelLengthZeroIsRejected) {
  std::vector<uint8_t> b = encode(frame({marker("L_HEEL", 0)}));
  put32(b, 52, 0);
  std::string why;
  EXPECT_FALSE(decode<mocap_frame_t>(b.data(), b.size(), &why));
  EXPECT_EQ(why, "mocap_frame_t: string 'markers[0].label' length 0 at byte 52 (LCM counts the NUL: at least 1)");
}

TEST(Wire, LabelRunningPastTheMessageOrWithoutNulIsRejected) {
  std::vector<uint8_t> b = encode(frame({marker("L_HEEL", 0)}));
  put32(b, 52, 41);  // 40 bytes follow the length: one too many
  std::string why;
  EXPECT_FALSE(decode<mocap_frame_t>(b.data(), b.size(), &why));
  EXPECT_EQ(why,
            "mocap_frame_t: truncated: string 'markers[0].label' of 41 bytes at byte 52, 40 left after its length");
  b = encode(frame({marker("L_HEEL", 0)}));
  b[56 + 6] = 'X';  // the NUL after "L_HEEL"
  EXPECT_FALSE(decode<mocap_frame_t>(b.data(), b.size(), &why));
  EXPECT_EQ(why, "mocap_frame_t: string 'markers[0].label' at byte 52 is not NUL-terminated");
}

// A 99-byte frame claiming 50 M markers made the generated decoder resize to 3.5 GB before any check.
TEST(Wire, FiftyMillionMarkersInNinetyNineBytesAreRejectedWithoutAllocating) {
  std::vector<uint8_t> b = encode(frame({marker("R_INSTEP1", 0)}));
  ASSERT_EQ(b.size(), 99u);
  put32(b, 48, 50000000u);
  resetLargestAllocation();
  std::string why;
  EXPECT_FALSE(decode<mocap_frame_t>(b.data(), b.size(), &why));
  EXPECT_EQ(why, "mocap_frame_t: count 'num_markers' = 50000000 at byte 48 outside [0, 4096]");
  EXPECT_LT(largestAllocation(), kSmallAlloc);
  put32(b, 48, 0xFFFFFFFFu);  // -1
  EXPECT_FALSE(decode<mocap_frame_t>(b.data(), b.size(), &why));
  EXPECT_EQ(why, "mocap_frame_t: count 'num_markers' = -1 at byte 48 outside [0, 4096]");
  // Within the limit but more markers than the bytes hold: truncated at the first missing one.
  put32(b, 48, 4096u);
  EXPECT_FALSE(decode<mocap_frame_t>(b.data(), b.size(), &why));
  EXPECT_EQ(why, "mocap_frame_t: truncated: string 'markers[1].label' length needs 4 bytes at byte 99, 0 left");
  EXPECT_LT(largestAllocation(), kSmallAlloc);
}

TEST(Wire, ASixKilobyteLabelIsValidWhenItFits) {
  const std::string big(6000, 'x');
  const std::vector<uint8_t> b = encode(frame({marker(big, 0), marker("L_TOE", 1)}));
  const auto m = decode<mocap_frame_t>(b.data(), b.size());
  ASSERT_TRUE(m);
  ASSERT_EQ(m->num_markers, 2);
  EXPECT_EQ(m->markers[0].label, big);
  EXPECT_EQ(m->markers[1].label, "L_TOE");
  EXPECT_FALSE(decode<mocap_frame_t>(b.data(), b.size() - 1));
}

TEST(Wire, TheLargestAllowedFrameIsAccepted) {
  std::vector<marker_t> ms;
  for (int i = 0; i < wire::kMaxMarkers; ++i) ms.push_back(marker("", i));
  const std::vector<uint8_t> b = encode(frame(ms));
  const auto m = decode<mocap_frame_t>(b.data(), b.size());
  ASSERT_TRUE(m);
  EXPECT_EQ(m->num_markers, 4096);
  ms.push_back(marker("", 4096));
  const std::vector<uint8_t> c = encode(frame(ms));
  std::string why;
  EXPECT_FALSE(decode<mocap_frame_t>(c.data(), c.size(), &why));
  EXPECT_EQ(why, "mocap_frame_t: count 'num_markers' = 4097 at byte 48 outside [0, 4096]");
}

TEST(Wire, CountLimitsOfRawBytesAndStatus) {
  raw_bytes_t r = sample<raw_bytes_t>();
  r.data.assign(64 * 1024, 0xAB);
  r.num_bytes = 64 * 1024;
  auto b = encode(r);
  EXPECT_TRUE(decode<raw_bytes_t>(b.data(), b.size()));
  r.data.push_back(1);
  r.num_bytes += 1;
  b = encode(r);
  std::string why;
  EXPECT_FALSE(decode<raw_bytes_t>(b.data(), b.size(), &why));
  EXPECT_NE(why.find("count 'num_bytes' = 65537"), std::string::npos) << why;

  status_t s = sample<status_t>();
  s.counter_names.assign(1025, "c");
  s.counter_values.assign(1025, 1);
  s.num_counters = 1025;
  b = encode(s);
  EXPECT_FALSE(decode<status_t>(b.data(), b.size(), &why));
  EXPECT_NE(why.find("count 'num_counters' = 1025"), std::string::npos) << why;
  s.counter_names.resize(1024);
  s.counter_values.resize(1024);
  s.num_counters = 1024;
  b = encode(s);
  EXPECT_TRUE(decode<status_t>(b.data(), b.size()));
}

TEST(Wire, AStringInsideAnArrayIsNamedByIndex) {
  status_t s = sample<status_t>();
  auto b = encode(s);
  // status_t: 8 hash, 8 utime, process(4+12), host(4+6), pid 4, state(4+8), 5 x int64, count 4, names...
  const size_t names = 8 + 8 + 16 + 10 + 4 + 12 + 40 + 4;
  const size_t second = names + 4 + 10;  // "late_gyro" + NUL
  put32(b, second, 0);
  std::string why;
  EXPECT_FALSE(decode<status_t>(b.data(), b.size(), &why));
  EXPECT_EQ(why, "status_t: string 'counter_names[1]' length 0 at byte " + std::to_string(second) +
                     " (LCM counts the NUL: at least 1)");
}

TEST(Wire, LayoutBuilderRefusesAnArrayWithoutADeclaredCount) {
  EXPECT_THROW(wire::Layout("x_t").i32("n").array(wire::Kind::kI64, "v", "n"), std::logic_error);
  EXPECT_THROW(wire::Layout("x_t").array(wire::Kind::kI64, "v", "missing"), std::logic_error);
  EXPECT_NO_THROW(wire::Layout("x_t").count("n", 10).array(wire::Kind::kI64, "v", "n"));
}

// The probe sees what the unchecked generated decoder does with a claimed count: it resizes first.
TEST(Wire, WithoutTheCheckTheGeneratedDecoderAllocatesTheClaimedCount) {
  std::vector<uint8_t> b = encode(frame({marker("R_INSTEP1", 0)}));
  put32(b, 48, 100000u);
  resetLargestAllocation();
  mocap_frame_t m;
  EXPECT_LT(m.decode(b.data(), 0, static_cast<int>(b.size())), 0);
  EXPECT_GE(largestAllocation(), 100000 * sizeof(marker_t));
}

TEST(Wire, EstimatorNodeCountsHostileFramesAsDecodeErrorsAndGoesOn) {
  int published = 0;
  EstimatorNode node(EstimatorConfig{}, [&](const std::string&, const std::vector<uint8_t>&, int64_t) { ++published; });
  std::vector<uint8_t> a = encode(frame({marker("L_HEEL", 0)}));
  put32(a, 52, 0x80000000u);
  std::vector<uint8_t> z = encode(frame({marker("L_HEEL", 0)}));
  put32(z, 52, 0);
  std::vector<uint8_t> big = encode(frame({marker("R_INSTEP1", 0)}));
  put32(big, 48, 50000000u);
  for (const auto* b : {&a, &z, &big}) EXPECT_FALSE(node.handle(channels::kMocap, b->data(), b->size()));
  EXPECT_EQ(node.decodeErrors(), 3);
  const std::vector<uint8_t> good = encode(frame({marker("L_HEEL", 0)}));
  EXPECT_TRUE(node.handle(channels::kMocap, good.data(), good.size()));
  EXPECT_EQ(node.decodeErrors(), 3);
  EXPECT_EQ(node.handled(), 4);
}

// Found by fuzzing: lcm-gen sizes a string by size() but writes it with strlen, so a label with a NUL inside made
// encode() return trailing zero bytes that every subscriber rejected (a QTM label with a NUL lost every frame).
TEST(Wire, AStringWithANulInsideIsRejectedAndEncodingCutsItThere) {
  std::vector<uint8_t> b = encode(frame({marker("L_HEEL", 0)}));
  b[56 + 2] = 0;  // "L_\0EEL"
  std::string why;
  EXPECT_FALSE(decode<mocap_frame_t>(b.data(), b.size(), &why));
  EXPECT_EQ(why, "mocap_frame_t: string 'markers[0].label' at byte 52 has a NUL before its end");
  const std::vector<uint8_t> e = encode(frame({marker(std::string("L_\0EEL", 6), 0), marker("R_TOE", 1)}));
  EXPECT_EQ(e.size(), 52u + (4 + 3 + 33) + (4 + 6 + 33));  // header, marker "L_", marker "R_TOE"
  const auto m = decode<mocap_frame_t>(e.data(), e.size());
  ASSERT_TRUE(m);
  EXPECT_EQ(m->markers[0].label, "L_");
  EXPECT_EQ(m->markers[1].label, "R_TOE");
  EXPECT_EQ(m->markers[1].id, 1);
}

// ---- decodeMocapInto and encodeMarkersWorld: straight between the wire and core's types ---------------------------
namespace {

// Bit for bit (NaNs included).
bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool sameFrame(const MocapFrame& a, const MocapFrame& b) {
  if (a.time_us != b.time_us || a.seq != b.seq || a.frame_number != b.frame_number ||
      a.markers.size() != b.markers.size())
    return false;
  for (size_t i = 0; i < a.markers.size(); ++i) {
    const Marker &x = a.markers[i], &y = b.markers[i];
    if (x.label != y.label || x.id != y.id || x.visible != y.visible || !sameBits(x.residual_m, y.residual_m))
      return false;
    for (int k = 0; k < 3; ++k) {
      if (!sameBits(x.p_m(k), y.p_m(k))) return false;
    }
  }
  return true;
}

// A frame of n markers with labels of varied lengths (empty, long, repeated), odd values (NaN, -0, infinities,
// extreme ids), from a seeded generator.
mocap_frame_t randomFrame(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::vector<marker_t> ms;
  for (int i = 0; i < n; ++i) {
    const int len = static_cast<int>(rng() % 4 == 0 ? rng() % 300 : rng() % 12);
    std::string label;
    for (int c = 0; c < len; ++c) label.push_back(static_cast<char>(1 + rng() % 255));
    marker_t m = marker(label, static_cast<int32_t>(rng()));
    m.x_m = u(rng);
    m.y_m = rng() % 7 == 0 ? std::nan("") : u(rng);
    m.z_m = rng() % 11 == 0 ? -0.0 : rng() % 13 == 0 ? -INFINITY : u(rng);
    m.visible = rng() % 5 != 0;
    m.residual_m = rng() % 3 == 0 ? NAN : static_cast<float>(u(rng));
    ms.push_back(m);
  }
  mocap_frame_t f = frame(ms);
  f.utime = static_cast<int64_t>(rng()) << 20;
  f.seq = static_cast<int64_t>(rng()) - (1ll << 31);
  f.frame_number = -static_cast<int64_t>(rng());
  return f;
}

}  // namespace

// The one-pass decoder gives the frame lcm-gen's decoder and fromLcm give, for frames of every size into one kept
// frame (labels changing, markers growing and shrinking), and rejects exactly what the wire check rejects: every
// truncation, a byte more, and single bytes changed anywhere.
TEST(WireDirect, MocapDecodedInOnePassIsTheFrameOfTheGeneratedDecoderAndRejectsWhatTheCheckRejects) {
  std::mt19937 rng(12);
  MocapFrame kept;
  int mutated_rejected = 0, mutated_accepted = 0;
  for (int round = 0; round < 300; ++round) {
    const int n = round % 10 == 0 ? 0 : static_cast<int>(rng() % 60);
    const std::vector<uint8_t> b = encode(randomFrame(rng, n));
    ASSERT_TRUE(decodeMocapInto(b.data(), b.size(), kept)) << round;
    const auto ref = decode<mocap_frame_t>(b.data(), b.size());
    ASSERT_TRUE(ref);
    EXPECT_TRUE(sameFrame(kept, fromLcm(*ref))) << round;
    const auto in = decodeInput(Stream::kMocap, b.data(), b.size());
    ASSERT_TRUE(in && std::holds_alternative<MocapFrame>(*in));
    EXPECT_TRUE(sameFrame(std::get<MocapFrame>(*in), kept)) << round;
    if (round % 30 == 0) {
      for (size_t len = 0; len < b.size(); ++len) EXPECT_FALSE(decodeMocapInto(b.data(), len, kept)) << len;
    }
    std::vector<uint8_t> longer = b;
    longer.push_back(0);
    EXPECT_FALSE(decodeMocapInto(longer.data(), longer.size(), kept));
    for (int k = 0; k < 20; ++k) {
      std::vector<uint8_t> m = b;
      m[rng() % m.size()] = static_cast<uint8_t>(rng() % 4 == 0 ? 0 : rng());
      const bool ok = !wire::check<mocap_frame_t>(m.data(), m.size());
      MocapFrame direct;
      ASSERT_EQ(decodeMocapInto(m.data(), m.size(), direct), ok) << round << " " << k;
      if (ok) {
        EXPECT_TRUE(sameFrame(direct, fromLcm(*decode<mocap_frame_t>(m.data(), m.size()))));
        ++mutated_accepted;
      } else {
        ++mutated_rejected;
      }
    }
  }
  // Both kinds of mutation were seen: a changed value in a field, and a broken length, NUL or count.
  EXPECT_GT(mutated_accepted, 1000);
  EXPECT_GT(mutated_rejected, 300);
  const std::vector<uint8_t> other = encode(sample<markers_world_t>());
  EXPECT_FALSE(decodeMocapInto(other.data(), other.size(), kept));  // another type's fingerprint
  EXPECT_FALSE(decodeMocapInto(nullptr, 0, kept));
  // The largest count the limit allows, in the bytes of two markers: rejected before any marker is made.
  std::vector<uint8_t> claims = encode(frame({marker("L_HEEL", 0), marker("R_HEEL", 1)}));
  put32(claims, 48, static_cast<uint32_t>(wire::kMaxMarkers));
  MocapFrame fresh;
  resetLargestAllocation();
  EXPECT_FALSE(decodeMocapInto(claims.data(), claims.size(), fresh));
  EXPECT_LT(largestAllocation(), 1024u);
  EXPECT_TRUE(fresh.markers.empty());
}

// encodeMarkersWorld writes the bytes of toLcm + lcm-gen's encoder, into one kept buffer, for every frame size; a
// label with a NUL inside is cut there, as LCM's encoder cuts it.
TEST(WireDirect, MarkersWorldEncodedStraightAreTheBytesOfTheGeneratedEncoder) {
  std::mt19937 rng(34);
  std::vector<uint8_t> kept;
  for (int round = 0; round < 300; ++round) {
    const int n = round % 10 == 0 ? 0 : static_cast<int>(rng() % 60);
    WorldMarkers w;
    w.time_us = static_cast<int64_t>(rng()) << 21;
    w.frame_number = static_cast<int64_t>(rng());
    w.method = static_cast<Method>(rng() % 12);
    w.cart.x_m = std::uniform_real_distribution<double>(-1e4, 1e4)(rng);
    w.cart.y_m = round % 17 == 0 ? std::nan("") : -0.5;
    w.cart.yaw_rad = 1e3 * (static_cast<double>(rng()) / rng.max() - 0.5);
    w.markers = fromLcm(randomFrame(rng, n)).markers;
    if (n > 2 && round % 7 == 0) w.markers[1].label = std::string("LH", 2) + '\0' + "EE";
    const int64_t seq = static_cast<int64_t>(rng()) * (round % 2 ? -1 : 1);
    encodeMarkersWorld(w, seq, kept);
    EXPECT_EQ(kept, encode(toLcm(w, seq))) << round;
    if (n > 2 && round % 7 == 0) {
      EXPECT_EQ(decode<markers_world_t>(kept.data(), kept.size())->markers[1].label, "LH");
    }
  }
}
