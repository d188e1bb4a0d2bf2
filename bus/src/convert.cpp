#include "mocart/convert.hpp"

#include "mocart/channels.hpp"
#include "mocart/core/bytes.hpp"

#include <algorithm>
#include <cstring>

namespace mocart {

static_assert(EncoderSample::kFlagLeftFault == encoders_t::FLAG_LEFT_FAULT &&
                  EncoderSample::kFlagRightFault == encoders_t::FLAG_RIGHT_FAULT &&
                  EncoderSample::kFlagDeviceReset == encoders_t::FLAG_DEVICE_RESET,
              "core's encoder flags are the message's");

namespace {
void markerFromLcm(const marker_t& m, Marker& k) {
  k.label.assign(m.label);
  k.id = m.id;
  k.p_m = {m.x_m, m.y_m, m.z_m};
  k.visible = m.visible;
  k.residual_m = m.residual_m;
}
Marker markerFromLcm(const marker_t& m) {
  Marker k;
  markerFromLcm(m, k);
  return k;
}
void markerToLcm(const Marker& m, marker_t& k) {
  k.label.assign(m.label);
  k.id = m.id;
  k.x_m = m.p_m.x();
  k.y_m = m.p_m.y();
  k.z_m = m.p_m.z();
  k.visible = m.visible;
  k.residual_m = static_cast<float>(m.residual_m);
}
}  // namespace

marker_t toLcm(const Marker& m) {
  marker_t k;
  markerToLcm(m, k);
  return k;
}

EncoderSample fromLcm(const encoders_t& m) {
  EncoderSample s;
  s.time_us = m.utime;
  s.seq = m.seq;
  s.left_count = m.left_count;
  s.right_count = m.right_count;
  s.flags = m.flags;
  return s;
}

GyroSample fromLcm(const gyro_t& m) {
  GyroSample s;
  s.time_us = m.utime;
  s.seq = m.seq;
  s.yaw_rate_radps = m.yaw_rate_radps;
  s.delta_angle_rad = m.delta_angle_rad;
  s.dt_s = m.dt_s;
  s.valid = m.valid;
  s.temperature_c = m.temperature_c;
  return s;
}

MocapFrame fromLcm(const mocap_frame_t& m) {
  MocapFrame f;
  f.time_us = m.utime;
  f.seq = m.seq;
  f.frame_number = m.frame_number;
  f.markers.reserve(m.markers.size());
  for (const marker_t& k : m.markers) f.markers.push_back(markerFromLcm(k));
  return f;
}

Marker fromLcm(const marker_t& m) { return markerFromLcm(m); }

WorldMarkers fromLcm(const markers_world_t& m) {
  WorldMarkers w;
  w.time_us = m.utime;
  w.frame_number = m.frame_number;
  w.method = static_cast<Method>(m.method);
  w.cart.time_us = m.utime;
  w.cart.method = w.method;
  w.cart.x_m = m.cart_x_m;
  w.cart.y_m = m.cart_y_m;
  w.cart.yaw_rad = m.cart_yaw_rad;
  w.markers.reserve(m.markers.size());
  for (const marker_t& k : m.markers) w.markers.push_back(markerFromLcm(k));
  return w;
}

sim::TruthSample fromLcm(const ground_truth_t& m) {
  sim::TruthSample t;
  t.time_us = m.utime;
  t.seq = m.seq;
  t.x_m = m.x_m;
  t.y_m = m.y_m;
  t.yaw_rad = m.yaw_rad;
  t.speed_mps = m.forward_speed_mps;
  t.yaw_rate_radps = m.yaw_rate_radps;
  t.distance_m = m.distance_m;
  t.stance = m.stance;
  t.markers.reserve(m.markers.size());
  for (const marker_t& k : m.markers) t.markers.push_back(markerFromLcm(k));
  return t;
}

CartPose fromLcm(const cart_pose_t& m) {
  CartPose p;
  p.time_us = m.utime;
  p.method = static_cast<Method>(m.method);
  p.x_m = m.x_m;
  p.y_m = m.y_m;
  p.yaw_rad = m.yaw_rad;
  p.forward_speed_mps = m.forward_speed_mps;
  p.yaw_rate_radps = m.yaw_rate_radps;
  for (int i = 0; i < 9; ++i) p.covariance[i] = m.covariance[i];
  p.distance_m = m.distance_m;
  p.stale_inputs = m.stale_inputs;
  p.valid = m.valid;
  return p;
}

namespace {
/// A sensor message's common head: utime and seq from the sample, the device and receive times.
template <class Msg, class Sample>
Msg stampedMessage(const Stamped<Sample>& st) {
  Msg m;
  m.utime = st.sample.time_us;
  m.seq = st.sample.seq;
  m.device_utime = st.device_utime;
  m.recv_utime = st.recv_utime;
  return m;
}
}  // namespace

encoders_t toLcm(const StampedEncoders& st) {
  auto m = stampedMessage<encoders_t>(st);
  m.left_count = st.sample.left_count;
  m.right_count = st.sample.right_count;
  m.flags = st.sample.flags;
  return m;
}

gyro_t toLcm(const StampedGyro& st) {
  auto m = stampedMessage<gyro_t>(st);
  m.yaw_rate_radps = st.sample.yaw_rate_radps;
  m.delta_angle_rad = st.sample.delta_angle_rad;
  m.dt_s = st.sample.dt_s;
  m.valid = st.sample.valid;
  m.temperature_c = static_cast<float>(st.sample.temperature_c);
  return m;
}

mocap_frame_t toLcm(const StampedMocap& st) {
  auto m = stampedMessage<mocap_frame_t>(st);
  m.frame_number = st.sample.frame_number;
  m.num_markers = static_cast<int32_t>(st.sample.markers.size());
  for (const Marker& k : st.sample.markers) m.markers.push_back(toLcm(k));
  return m;
}

encoders_t toLcm(const EncoderSample& s) { return toLcm(unstamped(s)); }
gyro_t toLcm(const GyroSample& s) { return toLcm(unstamped(s)); }
mocap_frame_t toLcm(const MocapFrame& f) { return toLcm(unstamped(f)); }

cart_pose_t toLcm(const CartPose& p, int64_t seq) {
  cart_pose_t m;
  m.utime = p.time_us;
  m.seq = seq;
  m.method = static_cast<int8_t>(p.method);
  m.x_m = p.x_m;
  m.y_m = p.y_m;
  m.yaw_rad = p.yaw_rad;
  m.forward_speed_mps = p.forward_speed_mps;
  m.yaw_rate_radps = p.yaw_rate_radps;
  for (int i = 0; i < 9; ++i) m.covariance[i] = p.covariance[i];
  m.distance_m = p.distance_m;
  m.stale_inputs = p.stale_inputs;
  m.valid = p.valid;
  return m;
}

markers_world_t toLcm(const WorldMarkers& w, int64_t seq) {
  markers_world_t m;
  m.utime = w.time_us;
  m.seq = seq;
  m.frame_number = w.frame_number;
  m.method = static_cast<int8_t>(w.method);
  m.cart_x_m = w.cart.x_m;
  m.cart_y_m = w.cart.y_m;
  m.cart_yaw_rad = w.cart.yaw_rad;
  m.num_markers = static_cast<int32_t>(w.markers.size());
  m.markers.resize(w.markers.size());
  for (size_t i = 0; i < w.markers.size(); ++i) markerToLcm(w.markers[i], m.markers[i]);
  return m;
}

vibration_t toLcm(const VibrationEstimate& v, int64_t seq) {
  vibration_t m;
  m.utime = v.time_us;
  m.seq = seq;
  m.frame_number = v.frame_number;
  m.method = static_cast<int8_t>(v.method);
  m.references = static_cast<int16_t>(std::min(v.references, 32767));
  m.valid = v.valid;
  m.applied = v.applied;
  for (int i = 0; i < 3; ++i) m.offset_m[i] = v.offset_m(i);
  return m;
}

ground_truth_t toLcm(const sim::TruthSample& t) {
  ground_truth_t m;
  m.utime = t.time_us;
  m.seq = t.seq;
  m.x_m = t.x_m;
  m.y_m = t.y_m;
  m.yaw_rad = t.yaw_rad;
  m.forward_speed_mps = t.speed_mps;
  m.yaw_rate_radps = t.yaw_rate_radps;
  m.distance_m = t.distance_m;
  m.stance = t.stance;
  m.num_markers = static_cast<int32_t>(t.markers.size());
  for (const Marker& k : t.markers) m.markers.push_back(toLcm(k));
  return m;
}

const char* poseChannel(Method m) {
  const MethodInfo* i = methodInfo(m);
  return i ? i->channel : "CART_POSE_UNKNOWN";
}

namespace {
/// Decoded into a message kept per thread: the generated message's arrays and labels are allocated once, not per
/// message (only the sample handed to the estimator is new).
template <class Msg>
std::optional<EstimatorInput> decodeAs(const void* data, size_t len) {
  thread_local Msg scratch{};
  if (decodeInto(data, len, scratch)) return EstimatorInput{fromLcm(scratch)};
  return std::nullopt;
}
}  // namespace

// ---- MOCAP in and MARKERS_WORLD out, straight between the wire and core's types ---------------------------------
// The two hot messages of a session (50 markers at 200 Hz, twice over with the smoother) are read and written here in
// one pass over their bytes, without lcm-gen's marker_t in between (which took a walk of the wire check, a decode and
// two copies of every label per marker). The rules are the wire check's and the layout lcm-gen's (both .lcm files):
// a unit test compares both ways with decodeInto/encodeInto over random and mutated messages, and the wire_decode
// fuzz target does so on every input.
namespace {

constexpr size_t kMocapHeader = 8 + 5 * 8 + 4;                     // fingerprint, five int64, num_markers
constexpr size_t kMarkersWorldHeader = 8 + 3 * 8 + 1 + 3 * 8 + 4;  // fingerprint, three int64, method, pose, count
constexpr size_t kMarkerFixed = 4 + 3 * 8 + 1 + 4;                 // id, x y z, visible, residual (after the label)

double beDouble(const uint8_t* p) {
  const uint64_t u = be64(p);
  double d;
  std::memcpy(&d, &u, 8);
  return d;
}
void putBeDouble(uint8_t* p, double d) {
  uint64_t u;
  std::memcpy(&u, &d, 8);
  putBe64(p, u);
}

/// One marker_t at p (end: the message's end) into k; the position after it, or nullptr if it breaks a rule.
const uint8_t* readMarker(const uint8_t* p, const uint8_t* end, Marker& k) {
  if (end - p < 4) return nullptr;
  const int32_t n = static_cast<int32_t>(be32(p));
  // LCM counts the NUL: at least 1, at most kMaxString characters, NUL-terminated, no NUL before the end.
  if (n < 1 || n - 1 > wire::kMaxString || static_cast<size_t>(end - p - 4) < static_cast<size_t>(n) + kMarkerFixed)
    return nullptr;
  const char* label = reinterpret_cast<const char*>(p + 4);
  const size_t chars = static_cast<size_t>(n) - 1;
  if (label[chars] != 0 || (chars && std::memchr(label, 0, chars))) return nullptr;
  // Frames of one stream repeat their labels: equal bytes are not copied again.
  if (k.label.size() != chars || std::memcmp(k.label.data(), label, chars) != 0) k.label.assign(label, chars);
  p += 4 + n;
  k.id = static_cast<int32_t>(be32(p));
  k.p_m = {beDouble(p + 4), beDouble(p + 12), beDouble(p + 20)};
  k.visible = p[28] != 0;
  k.residual_m = beFloat(p + 29);
  return p + kMarkerFixed;
}

uint64_t mocapFingerprint() {
  static const uint64_t h = static_cast<uint64_t>(mocap_frame_t::getHash());
  return h;
}
uint64_t markersWorldFingerprint() {
  static const uint64_t h = static_cast<uint64_t>(markers_world_t::getHash());
  return h;
}

}  // namespace

bool decodeMocapInto(const void* data, size_t len, MocapFrame& f) {
  const auto* p = static_cast<const uint8_t*>(data);
  if (!p || len < kMocapHeader || be64(p) != mocapFingerprint()) return false;
  const uint8_t* end = p + len;
  f.time_us = static_cast<int64_t>(be64(p + 8));
  f.seq = static_cast<int64_t>(be64(p + 16));
  f.frame_number = static_cast<int64_t>(be64(p + 24));
  f.layout_id = 0;  // labels in the frame itself
  const int32_t n = static_cast<int32_t>(be32(p + 48));
  // A marker is at least 38 bytes (an empty label): a count the bytes cannot hold allocates nothing.
  if (n < 0 || n > wire::kMaxMarkers || static_cast<size_t>(n) * (4 + 1 + kMarkerFixed) > len - kMocapHeader)
    return false;
  f.markers.resize(static_cast<size_t>(n));
  p += kMocapHeader;
  for (Marker& k : f.markers) {
    if (!(p = readMarker(p, end, k))) return false;
  }
  return p == end;  // no bytes after the last field
}

void encodeMarkersWorld(const WorldMarkers& w, int64_t seq, std::vector<uint8_t>& buf) {
  // Labels as LCM writes them: up to their first NUL.
  size_t size = kMarkersWorldHeader;
  for (const Marker& m : w.markers) size += 4 + std::strlen(m.label.c_str()) + 1 + kMarkerFixed;
  buf.resize(size);
  uint8_t* p = buf.data();
  putBe64(p, markersWorldFingerprint());
  putBe64(p + 8, static_cast<uint64_t>(w.time_us));
  putBe64(p + 16, static_cast<uint64_t>(seq));
  putBe64(p + 24, static_cast<uint64_t>(w.frame_number));
  p[32] = static_cast<uint8_t>(static_cast<int8_t>(w.method));
  putBeDouble(p + 33, w.cart.x_m);
  putBeDouble(p + 41, w.cart.y_m);
  putBeDouble(p + 49, w.cart.yaw_rad);
  putBe32(p + 57, static_cast<uint32_t>(w.markers.size()));
  p += kMarkersWorldHeader;
  for (const Marker& m : w.markers) {
    const size_t chars = std::strlen(m.label.c_str());
    putBe32(p, static_cast<uint32_t>(chars + 1));
    std::memcpy(p + 4, m.label.c_str(), chars + 1);
    p += 4 + chars + 1;
    putBe32(p, static_cast<uint32_t>(m.id));
    putBeDouble(p + 4, m.p_m.x());
    putBeDouble(p + 12, m.p_m.y());
    putBeDouble(p + 20, m.p_m.z());
    p[28] = m.visible ? 1 : 0;
    putBeFloat(p + 29, static_cast<float>(m.residual_m));
    p += kMarkerFixed;
  }
}

std::optional<EstimatorInput> decodeInput(Stream s, const void* data, size_t len) {
  switch (s) {
    case Stream::kEncoders: return decodeAs<encoders_t>(data, len);
    case Stream::kGyro: return decodeAs<gyro_t>(data, len);
    case Stream::kMocap: {
      MocapFrame f;
      if (!decodeMocapInto(data, len, f)) return std::nullopt;
      return f;
    }
  }
  return std::nullopt;
}

// The registry's ids and bits are the wire's.
static_assert(static_cast<int>(Method::kFoot) == cart_pose_t::METHOD_FOOT);
static_assert(static_cast<int>(Method::kFootRaw) == cart_pose_t::METHOD_FOOT_RAW);
static_assert(static_cast<int>(Method::kOdom) == cart_pose_t::METHOD_ODOM);
static_assert(static_cast<int>(Method::kGyro) == cart_pose_t::METHOD_GYRO);
static_assert(static_cast<int>(Method::kFused) == cart_pose_t::METHOD_FUSED);
static_assert(static_cast<int>(Method::kFusedSmoothed) == cart_pose_t::METHOD_FUSED_SMOOTHED);
static_assert(static_cast<int>(Method::kGyroClosed) == cart_pose_t::METHOD_GYRO_CLOSED);
static_assert(static_cast<int>(Method::kFusedClosed) == cart_pose_t::METHOD_FUSED_CLOSED);
static_assert(input(Stream::kEncoders).stale_bit == cart_pose_t::STALE_ENCODERS);
static_assert(input(Stream::kGyro).stale_bit == cart_pose_t::STALE_GYRO);
static_assert(input(Stream::kMocap).stale_bit == cart_pose_t::STALE_MOCAP);

}  // namespace mocart
