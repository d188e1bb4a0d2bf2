// Writes the seed corpus of every fuzz target (tests/fuzz/corpus/<target>/) from real frames: the public KVH test
// vectors and DSP-3000 reference strings of the unit tests, the project's own encoders for the other devices, a
// simulated session for the bus messages, the session file. Run by hand after changing a protocol:
//   build/bin/fuzz_make_seeds tests/fuzz/corpus
// Each seed is small (a few kB at most) and starts with the bytes its target reads as options (see each target).
#include "c3d_images.hpp"
#include "encoder_decoders.hpp"
#include "kvh_format_a.hpp"
#include "mcu_protocol.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/bytes.hpp"
#include "mocart/core/checkpoint.hpp"
#include "mocart/core/estimator.hpp"
#include "mocart/io/c3d_processor.hpp"
#include "mocart/io/marker_files.hpp"
#include "mocart/logio.hpp"
#include "mocart/sim_events.hpp"
#include "qtm_protocol.hpp"

#include <ezc3d/ezc3d_all.h>
#include <mocart/cart_session_t.hpp>
#include <mocart/clock_ping_t.hpp>
#include <mocart/clock_pong_t.hpp>
#include <mocart/estimator_ack_t.hpp>
#include <mocart/raw_bytes_t.hpp>
#include <mocart/session_info_t.hpp>
#include <mocart/status_t.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

using namespace mocart;
using namespace mocart::drivers;
namespace fs = std::filesystem;

namespace {

using Bytes = std::vector<uint8_t>;
fs::path g_root;

void put(const std::string& target, const std::string& name, const Bytes& b) {
  fs::create_directories(g_root / target);
  std::ofstream(g_root / target / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
Bytes cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}
Bytes str(const std::string& s) { return Bytes(s.begin(), s.end()); }
Bytes hex(const std::string& h) {
  Bytes b;
  for (size_t i = 0; i + 1 < h.size(); i += 2)
    b.push_back(static_cast<uint8_t>(std::stoi(h.substr(i, 2), nullptr, 16)));
  return b;
}
Bytes slurp(const fs::path& p, size_t max = SIZE_MAX) {
  std::ifstream in(p, std::ios::binary);
  Bytes b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (b.size() > max) b.resize(max);
  return b;
}

// The public KVH Format A frames of tests/unit/test_gyro_protocols.cpp (two good, one bad CRC).
const char* kKvh1 = "FE81FF55B3D0BBE732193EF430AC19A5BA8F78D63A2905943F7ECBD47768001DADC5F651";
const char* kKvh2 = "FE81FF553B041F78B9B96613BA234B38BB7C0410B8DEF4803F7F4B7B701F001DF12FB6EE";
const char* kKvhBad = "FE81FF55B46B86C6B44F5B83B4106D09BB713CB7BBABD9143F7E319A7769001D95BBDB4F";

Bytes kvhStream() {
  Bytes s = cat({hex(kKvh1), hex(kKvh2), hex(kKvhBad)});
  for (int i = 0; i < 4; ++i) {
    KvhAFrame f;
    f.gyro = {0.001f * static_cast<float>(i), -0.002f, 0.0123f * static_cast<float>(i)};
    f.status = 0x77;
    f.seq = static_cast<uint8_t>(126 + i) & 127;
    f.temperature_c = 31;
    const auto e = encodeKvhA(f);
    s.insert(s.end(), e.begin(), e.end());
  }
  return s;
}
Bytes dspStream() {
  return str(
      "733   1\r\n       0.015733   1\r\n      -1.250000   0\r\n   3.5   1\r\nxx garbage\r\n  10.0   1\r\n"
      "  10.5   1\r\n  11.5   1\r\n");
}
Bytes mcuStream() {
  Bytes s;
  for (uint32_t i = 0; i < 5; ++i) {
    McuCounts c;
    c.seq = i == 3 ? 0 : 4294967294u + i;  // sequence wrap, then a restart
    c.device_time_us = 4294960000u + 10000 * i;
    c.left = static_cast<int32_t>(2147483000u + 300u * i);  // wraps to negative: the 32-bit counter overflows
    c.right = -5 - static_cast<int32_t>(i);
    c.flags = i == 0 ? McuParser::kFlagReset : i == 4 ? McuParser::kFlagLeftFault : 0;
    const auto e = encodeMcuCounts(c);
    s.insert(s.end(), e.begin(), e.end());
  }
  s.insert(s.end(), {0xA5, 0x5A, 9, 2, 0, 0, 0, 0});  // unknown type, bad CRC
  return s;
}
Bytes counterEvents() {
  Bytes s;
  for (uint64_t i = 0; i < 3; ++i) {
    for (uint8_t parent : {uint8_t(0), uint8_t(1)}) {
      CounterEvent e;
      e.timestamp_ns = 5000000000ull + 10000000ull * i;
      e.value = 4294967290ull + 3 * i + parent;
      e.component_type = 1;
      e.parent = parent;
      const auto b = encodeCounterEvent(e);
      s.insert(s.end(), b.begin(), b.end());
    }
  }
  CounterEvent err;
  err.status = 5;
  const auto b = encodeCounterEvent(err);
  s.insert(s.end(), b.begin(), b.end());
  return s;
}
Bytes qtmStream() {
  Bytes s = encodeQtmString(QtmPacketType::kCommand, "QTM RT Interface connected");
  const auto x = encodeQtmString(QtmPacketType::kXml, qtm3dParametersXml({"L_HEEL", "L_TOE", "R_HEEL"}, 100));
  s.insert(s.end(), x.begin(), x.end());
  for (uint32_t k = 1; k <= 3; ++k) {
    QtmFrame f;
    f.timestamp_us = 1000000 + 10000ull * k;
    f.frame_number = k == 3 ? 7 : k;
    f.has_markers = true;
    f.component = k == 1 ? QtmComponent::k3d : k == 2 ? QtmComponent::k3dRes : QtmComponent::k3dNoLabels;
    f.markers = {
        {100.f * static_cast<float>(k), 20.f, 5.f, 0.3f, 11}, {NAN, NAN, NAN, -1.f, 12}, {300.f, -20.f, 3.f, 0.2f, 13}};
    const auto d = encodeQtmData(f, k == 2);
    s.insert(s.end(), d.begin(), d.end());
  }
  const auto e = encodeQtmString(QtmPacketType::kError, "Parse error");
  const auto n = encodeQtmPacket(QtmPacketType::kNoMoreData, {});
  s.insert(s.end(), e.begin(), e.end());
  s.insert(s.end(), n.begin(), n.end());
  return s;
}

// A short simulated session (every sensor), as bus messages.
std::vector<SimEvent> session(double seconds) {
  sim::ScenarioConfig cfg = sim::namedScenario("rectangle_cw");
  sim::Scenario sc(cfg, 3, 1700000000000000);
  std::vector<SimEvent> all = simEvents(sc, kSimEncoders | kSimGyro | kSimMocap, 1.0);
  std::vector<SimEvent> out;
  for (const auto& e : all) {
    if (e.utime - all.front().utime > static_cast<int64_t>(seconds * 1e6)) break;
    out.push_back(e);
  }
  return out;
}
// The raw mode of fuzz_estimator_node: [channel index][u16 length LE][bytes] per message.
Bytes estimatorRaw(const std::vector<SimEvent>& ev, size_t max_bytes) {
  Bytes s{1};
  for (const auto& e : ev) {
    const uint8_t ch = e.channel == "ENCODERS" ? 0 : e.channel == "GYRO" ? 1 : e.channel == "MOCAP" ? 2 : 3;
    if (s.size() + 3 + e.bytes.size() > max_bytes) break;
    s.push_back(ch);
    appendLe16(s, static_cast<uint16_t>(e.bytes.size()));
    s.insert(s.end(), e.bytes.begin(), e.bytes.end());
  }
  return s;
}

template <class T>
Bytes body(uint8_t type_index, const T& m) {  // fuzz_wire_decode: [type index] + message without its fingerprint
  const Bytes e = encode(m);
  Bytes b{type_index};
  b.insert(b.end(), e.begin() + 8, e.end());
  return b;
}

Bytes trcFile() {
  return str(
      "PathFileType\t4\t(X/Y/Z)\tseed.trc\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
      "100.00\t100.00\t3\t2\tmm\t100.00\t1\t3\n"
      "Frame#\tTime\tL_HEEL\t\t\tR_TOE\t\t\n"
      "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
      "\n"
      "1\t0.000\t100.0\t200.0\t30.0\t110.0\t-150.0\t25.0\n"
      "2\t0.010\t101.5\t200.1\t30.2\t\t\t\n"
      "3\t0.020\t103.0\t200.2\t30.1\t112.0\t-150.2\t24.9\n");
}

Bytes c3dFile(const fs::path& tmp) {
  ezc3d::c3d c;
  c.point(std::vector<std::string>{"L_HEEL", "R_TOE"});
  ezc3d::ParametersNS::GroupNS::Parameter rate("RATE");
  rate.set(std::vector<double>{100.0});
  c.parameter("POINT", rate);
  for (int k = 0; k < 4; ++k) {
    ezc3d::DataNS::Points3dNS::Points pts;
    for (int m = 0; m < 2; ++m) {
      ezc3d::DataNS::Points3dNS::Point p;
      p.x(100.0 + k + 10 * m);
      p.y(200.0);
      p.z(30.0 - m);
      p.residual(k == 2 && m == 1 ? -1.0 : 0.5);
      pts.point(p);
    }
    ezc3d::DataNS::Frame f;
    f.add(pts);
    c.frame(f);
  }
  c.write(tmp.string());
  return slurp(tmp);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_make_seeds CORPUS_DIR (tests/fuzz/corpus)\n";
    return 2;
  }
  g_root = argv[1];
  const fs::path src = fs::path(MOCART_SOURCE_DIR);

  // Parsers: [chunk-size byte] + stream; 0 = all at once.
  for (uint8_t chunk : {uint8_t(0), uint8_t(1), uint8_t(7)}) {
    const std::string n = "chunk" + std::to_string(chunk);
    put("kvh_format_a", n, cat({{chunk}, kvhStream()}));
    put("dsp3000", n, cat({{chunk}, dspStream()}));
    put("mcu_protocol", n, cat({{chunk}, mcuStream()}));
    put("linux_counter", n, cat({{chunk}, counterEvents()}));
    put("qtm_protocol", n, cat({{chunk}, qtmStream()}));
  }
  put("linux_counter", "sysfs", cat({{0}, str("0 0\n4294967295 12\n13 x\n\n  7   8  \n")}));

  // Decoders: [config byte][chunk byte][receive-step byte] + stream.
  put("gyro_decoders", "kvh_rate_z", cat({{0x04 | 0x02 * 0 | (2 << 1)}, {0}, {100}, kvhStream()}));
  put("gyro_decoders", "kvh_delta_deg_x", cat({{0x04 | 0x10 | 0x20}, {5}, {3}, kvhStream()}));
  put("gyro_decoders", "dsp_rate", cat({{0x01 | 0x04}, {0}, {100}, dspStream()}));
  put("gyro_decoders", "dsp_integrated", cat({{0x01 | 0x04 | 0x80}, {3}, {100}, dspStream()}));
  put("gyro_decoders", "dsp_incremental", cat({{0x01 | 0x04 | 0x40}, {1}, {100}, dspStream()}));
  put("encoder_decoders", "mcu", cat({{0x00}, {0}, {100}, mcuStream()}));
  put("encoder_decoders", "mcu_chunked", cat({{0x0C}, {5}, {100}, mcuStream()}));
  put("encoder_decoders", "counter_events", cat({{0x01 | 0x40 | 0x80}, {0}, {100}, counterEvents()}));
  put("encoder_decoders", "sysfs", cat({{0x02}, {0}, {100}, str("0 0\n10 12\n4294967295 4294967290\n3 1\n")}));
  put("mocap_decoders", "qtm", cat({{0x00}, {0}, {100}, qtmStream()}));
  put("mocap_decoders", "qtm_rotated_chunked", cat({{0x07}, {9}, {100}, qtmStream()}));

  // Bus messages: every type once, and the simulated session.
  const auto ev = session(0.6);
  for (const auto& e : ev) {
    if (e.channel == "MOCAP") {
      put("wire_decode", "mocap_frame_t", cat({{3}, Bytes(e.bytes.begin() + 8, e.bytes.end())}));
      break;
    }
  }
  encoders_t enc{};
  enc.utime = 1700000000000000, enc.seq = 3, enc.left_count = -7, enc.right_count = 9, enc.flags = 4;
  put("wire_decode", "encoders_t", body(0, enc));
  gyro_t gy{};
  gy.utime = 1700000000000000, gy.seq = 4, gy.yaw_rate_radps = 0.1, gy.delta_angle_rad = NAN, gy.dt_s = 0.01;
  gy.valid = true, gy.temperature_c = NAN;
  put("wire_decode", "gyro_t", body(1, gy));
  marker_t mk{};
  mk.label = "L_HEEL", mk.id = 2, mk.x_m = 0.1, mk.visible = true, mk.residual_m = 0.0003f;
  put("wire_decode", "marker_t", body(2, mk));
  cart_pose_t cp{};
  cp.utime = 1, cp.seq = 2, cp.method = 4, cp.valid = true;
  put("wire_decode", "cart_pose_t", body(4, cp));
  markers_world_t mw{};
  mw.markers = {mk, mk};
  mw.num_markers = 2;
  put("wire_decode", "markers_world_t", body(5, mw));
  ground_truth_t gt{};
  gt.markers = {mk};
  gt.num_markers = 1;
  put("wire_decode", "ground_truth_t", body(6, gt));
  session_info_t si{};
  si.scenario = "rectangle_cw", si.path_kind = "rectangle", si.seed = 3;
  put("wire_decode", "session_info_t", body(7, si));
  status_t st{};
  st.process = "mocart-gyro", st.host = "cart", st.state = "running", st.counter_names = {"late", "x"};
  st.counter_values = {1, 2};
  st.num_counters = 2;
  put("wire_decode", "status_t", body(8, st));
  estimator_ack_t ack{};
  ack.channel = "GYRO";
  put("wire_decode", "estimator_ack_t", body(9, ack));
  raw_bytes_t rb{};
  rb.source = "/dev/mocart-gyro kvh_format_a";
  rb.data = hex(kKvh1);
  rb.num_bytes = static_cast<int32_t>(rb.data.size());
  put("wire_decode", "raw_bytes_t", body(10, rb));
  cart_session_t cs{};
  cs.utime = 1, cs.cart = "lab-cart", cs.session_id = "20261215-031502", cs.start_utime = 2, cs.state = "running";
  put("wire_decode", "cart_session_t", body(11, cs));
  clock_ping_t cping{};
  cping.utime = 1, cping.nonce = 2, cping.process = "ESTIMATOR", cping.host = "cart-b", cping.pid = 7;
  put("wire_decode", "clock_ping_t", body(12, cping));
  clock_pong_t cpong{};
  cpong.utime = 4, cpong.ping_utime = 1, cpong.recv_utime = 3, cpong.nonce = 2, cpong.process = "ESTIMATOR";
  cpong.host = "cart-b", cpong.pid = 7, cpong.reference_host = "cart-a", cpong.reference_pid = 9;
  put("wire_decode", "clock_pong_t", body(13, cpong));

  // The estimator's checkpoint half-way through a simulated rectangle: as a file, and as a payload to wrap ([0] +).
  {
    sim::Scenario sc(sim::namedScenario("rectangle_cw"), 3, 1700000000000000);
    Estimator est{EstimatorConfig{}};
    std::vector<std::pair<int64_t, EstimatorInput>> in;
    for (auto& e : sc.encoders()) in.push_back({e.time_us, e});
    for (auto& e : sc.gyro()) in.push_back({e.time_us, e});
    for (auto& e : sc.mocap()) in.push_back({e.time_us, e});
    std::stable_sort(in.begin(), in.end(), [](auto& a, auto& b) { return a.first < b.first; });
    for (size_t i = 0; i < in.size() / 2; ++i) est.push(in[i].second);
    Checkpoint c;
    c.estimator = est.checkpoint();
    c.output_seq = {{"CART_POSE_ODOM", 41}, {"MARKERS_WORLD", 40}};
    const Bytes file = encodeCheckpoint(c);
    put("checkpoint", "mid_session_file", file);
    put("checkpoint", "mid_session_payload", cat({{0}, Bytes(file.begin() + 16, file.end() - 4)}));
  }

  // The estimator: a simulated session on the bus (raw mode), and structured operations.
  put("estimator_node", "sim_session", estimatorRaw(ev, 6000));
  put("estimator_node", "sim_session_window0", [&] {
    Bytes b = estimatorRaw(ev, 3000);
    b[0] = 1 | 2 | 16;
    return b;
  }());
  Bytes ops{0};
  for (int i = 0; i < 60; ++i) {
    const uint8_t op = static_cast<uint8_t>(i % 3);
    ops.insert(ops.end(), {op, 0x10, 0x27, 1, 1, 0x40, 0, 0x40, 0, 3, 7, 0x30, 0x00, 0x20, 0x01, 0x10, 0x00, 5});
  }
  put("estimator_node", "structured", ops);

  // Logs: a small log written by LogWriter in log chunks and plain, the start of a real lcm-logger log, the truncated
  // 29-byte one.
  const fs::path tmp = fs::temp_directory_path() / "mocart_fuzz_seed.tmp";
  for (const bool chunks : {true, false}) {
    {
      LogWriter::Options o;
      o.chunks = chunks;
      o.chunk_bytes = 2048;  // several chunks
      LogWriter w(tmp.string(), o);
      for (size_t i = 0; i < ev.size() && i < 40; ++i) w.write(ev[i].utime, ev[i].channel, ev[i].bytes);
    }
    put("log_reader", chunks ? "sim_chunks" : "sim", slurp(tmp));
  }
  put("log_reader", "maebot_head", slurp(src / "tests/data/maebot2016/convex_tsnowak.log", 3000));
  put("log_reader", "truncated29",
      {0xED, 0xA1, 0xDA, 0x01, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0x10, 0, 0, 0, 'A'});

  // Config: the full example file and small pieces.
  put("config", "session.yaml", slurp(src / "config/session.yaml"));
  put("config", "small.yaml",
      str("cart:\n  wheel_separation_m: 0.55\nestimator:\n  markers_method: odom\n  inputs: "
          "[encoders, gyro]\n  foot:\n    kalman:\n      gate_sigma: 4\ndrivers:\n  mocap:\n"
          "    rotation_rpy_deg: [90, 0, 0]\n    port: 22223\nlcm:\n  url: \"memq://\"\n"));
  put("config", "flow.yaml",
      str("{cart: {counts_per_rev: 2048}, sim: {gyro: {rate_hz: 200}}, drivers: {gyro: "
          "{protocol: dsp3000, sign: -1, raw_capture: true}}}\n"));

  // Marker files: [units byte] + TRC; C3D as written by ezc3d.
  put("trc", "seed", cat({{0}, trcFile()}));
  put("trc", "seed_m", cat({{2}, trcFile()}));
  put("c3d", "seed", c3dFile(tmp));
  // The processor converter: [target byte] + image (hand-made int16 and float images, ezc3d's, in every processor).
  {
    namespace c3d = mocart::io::c3d;
    const std::vector<std::pair<std::string, Bytes>> images = {{"int16", mocart::fuzz::c3d_images::makeIntel(false)},
                                                               {"float", mocart::fuzz::c3d_images::makeIntel(true)},
                                                               {"ezc3d", c3dFile(tmp)}};
    for (const auto& [name, intel] : images) {
      put("c3d_processor", name + "_intel_to_mips", cat({{2}, intel}));
      put("c3d_processor", name + "_mips_to_intel", cat({{0}, c3d::convert(intel, c3d::Processor::kMips)}));
      put("c3d_processor", name + "_dec_to_intel", cat({{0}, c3d::convert(intel, c3d::Processor::kDec)}));
    }
  }
  // LCM datagrams: records [sender][length, 2 bytes][datagram]. A short message, then one large message in three
  // fragments (LCM's layout with a small fragment size), the second sender's fragments interleaved, one missing.
  {
    auto be = [](uint32_t v, int bytes) {
      Bytes b;
      for (int i = bytes - 1; i >= 0; --i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
      return b;
    };
    auto record = [&](uint8_t sender, const Bytes& d) {
      return cat({{sender}, be(static_cast<uint32_t>(d.size()), 2), d});
    };
    auto frag = [&](uint32_t seq, uint32_t size, uint32_t offset, uint16_t no, uint16_t n, const Bytes& body) {
      return cat({be(0x4c433033, 4), be(seq, 4), be(size, 4), be(offset, 4), be(no, 2), be(n, 2), body});
    };
    const Bytes shortm = cat({be(0x4c433032, 4), be(1, 4), str("GYRO"), {0}, Bytes(24, 0x11)});
    const Bytes data(200, 0x5a);
    const Bytes f0 = frag(2, 200, 0, 0, 3, cat({str("MARKERS_WORLD"), {0}, Bytes(data.begin(), data.begin() + 80)}));
    const Bytes f1 = frag(2, 200, 80, 1, 3, Bytes(data.begin() + 80, data.begin() + 160));
    const Bytes f2 = frag(2, 200, 160, 2, 3, Bytes(data.begin() + 160, data.end()));
    put("lcm_datagram", "short_and_large",
        cat({record(1, shortm), record(2, f0), record(3, f0), record(2, f1), record(2, f2), record(3, f2)}));
    put("lcm_datagram", "short", record(1, shortm));
  }
  fs::remove(tmp);
  std::cout << "seeds written under " << g_root << "\n";
  return 0;
}
