// mocart::decode<T> (wire::check, then lcm-gen's decoder) for every mocart type on arbitrary bytes. Differential:
// whatever the check accepts, the generated decoder must accept too, and re-encoding gives back the same bytes.
// Nothing may throw, read out of bounds or allocate more than the bytes describe. The one-pass MOCAP decoder and
// MARKERS_WORLD encoder (convert.hpp) are checked against lcm-gen's on the same bytes.
#include "fuzz_input.hpp"
#include "mocart/convert.hpp"

#include <mocart/cart_session_t.hpp>
#include <mocart/clock_ping_t.hpp>
#include <mocart/clock_pong_t.hpp>
#include <mocart/estimator_ack_t.hpp>
#include <mocart/log_chunk_t.hpp>
#include <mocart/log_metadata_t.hpp>
#include <mocart/log_source_t.hpp>
#include <mocart/marker_layout_t.hpp>
#include <mocart/markers_world_points_t.hpp>
#include <mocart/mocap_points_t.hpp>
#include <mocart/raw_bytes_t.hpp>
#include <mocart/recorder_status_t.hpp>
#include <mocart/session_info_t.hpp>
#include <mocart/status_t.hpp>

using namespace mocart;

namespace {
template <class T>
void one(const uint8_t* data, size_t size) {
  std::string why;
  const bool passes = !wire::check<T>(data, size).has_value();
  const auto m = decode<T>(data, size, &why);
  if (passes && !m)
    std::fprintf(stderr, "%s: the check passed but: %s\n", wire::layoutOf<T>().name.c_str(), why.c_str());
  FUZZ_CHECK(passes == m.has_value());
  if (m) {
    const auto again = encode(*m);
    FUZZ_CHECK(again.size() == size && std::memcmp(again.data(), data, size) == 0);
  }
}
// The one-pass codecs of the two hot messages against lcm-gen's: decodeMocapInto accepts what decode accepts and
// gives fromLcm's frame; encodeMarkersWorld of a decoded message writes the bytes lcm-gen's encoder writes.
bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
// lcm-gen's decoder copies a boolean's byte into the bool as it is (0x52 stays 0x52, and its encoder writes it back);
// the one-pass codecs read any byte but 0 as true and write true as 1. Compared by that meaning.
bool truth(const bool& b) {
  unsigned char c;
  std::memcpy(&c, &b, 1);
  return c != 0;
}
void direct(const uint8_t* data, size_t size) {
  MocapFrame f;
  const auto mocap = decode<mocap_frame_t>(data, size);
  FUZZ_CHECK(decodeMocapInto(data, size, f) == mocap.has_value());
  if (mocap) {
    const MocapFrame g = fromLcm(*mocap);
    FUZZ_CHECK(f.time_us == g.time_us && f.seq == g.seq && f.frame_number == g.frame_number &&
               f.markers.size() == g.markers.size());
    for (size_t i = 0; i < f.markers.size(); ++i) {
      const Marker &a = f.markers[i], &b = g.markers[i];
      FUZZ_CHECK(a.label == b.label && a.id == b.id && truth(a.visible) == truth(b.visible) &&
                 sameBits(a.residual_m, b.residual_m) && sameBits(a.p_m.x(), b.p_m.x()) &&
                 sameBits(a.p_m.y(), b.p_m.y()) && sameBits(a.p_m.z(), b.p_m.z()));
    }
  }
  if (const auto m = decode<markers_world_t>(data, size)) {
    WorldMarkers w = fromLcm(*m);
    for (Marker& k : w.markers) k.visible = truth(k.visible);
    std::vector<uint8_t> again;
    encodeMarkersWorld(w, m->seq, again);
    FUZZ_CHECK(again == encode(toLcm(w, m->seq)));
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // The first byte picks a type's fingerprint to put in front, so that the fuzzer reaches the fields of every type
  // without having to guess 8-byte hashes; a first byte >= 14 leaves the bytes as they are.
  std::vector<uint8_t> b;
  if (size >= 1 && data[0] < 14) {
    static const int64_t hashes[] = {encoders_t::getHash(),      gyro_t::getHash(),         marker_t::getHash(),
                                     mocap_frame_t::getHash(),   cart_pose_t::getHash(),    markers_world_t::getHash(),
                                     ground_truth_t::getHash(),  session_info_t::getHash(), status_t::getHash(),
                                     estimator_ack_t::getHash(), raw_bytes_t::getHash(),    cart_session_t::getHash(),
                                     clock_ping_t::getHash(),    clock_pong_t::getHash()};
    const auto h = static_cast<uint64_t>(hashes[data[0]]);
    for (int i = 7; i >= 0; --i) b.push_back(static_cast<uint8_t>(h >> (8 * i)));
    b.insert(b.end(), data + 1, data + size);
  } else {
    b.assign(data, data + size);
  }
  const uint8_t* p = b.data();
  const size_t n = b.size();
#define MOCART_FUZZ_ONE(T) one<T>(p, n);
  MOCART_WIRE_TYPES(MOCART_FUZZ_ONE)
#undef MOCART_FUZZ_ONE
  direct(p, n);
  return 0;
}
