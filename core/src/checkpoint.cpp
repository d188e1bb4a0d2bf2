#include "mocart/core/checkpoint.hpp"

#include "mocart/core/bytes.hpp"
#include "mocart/core/safe_math.hpp"
#include "mocart/core/state_bytes.hpp"

#include <cmath>
#include <limits>

namespace mocart {

namespace {
constexpr uint8_t kMagic[4] = {'M', 'C', 'K', 'P'};
constexpr size_t kHeaderBytes = 4 + 4 + 8;
constexpr size_t kPoseBytes = 1 + 8 + 5 * 8 + 9 * 8 + 8 + 8 + 1;

void writePose(StateWriter& w, const CartPose& p) {
  w.u8(static_cast<uint8_t>(p.method));
  w.i64(p.time_us);
  for (double v : {p.x_m, p.y_m, p.yaw_rad, p.forward_speed_mps, p.yaw_rate_radps}) w.f64(v);
  for (double v : p.covariance) w.f64(v);
  w.f64(p.distance_m);
  w.i64(p.stale_inputs);
  w.boolean(p.valid);
}

CartPose readPose(StateReader& r) {
  CartPose p;
  p.method = static_cast<Method>(static_cast<int8_t>(r.u8()));
  p.time_us = r.i64();
  for (double* v : {&p.x_m, &p.y_m, &p.yaw_rad, &p.forward_speed_mps, &p.yaw_rate_radps}) *v = r.f64();
  for (double& v : p.covariance) v = r.f64();
  p.distance_m = r.f64();
  p.stale_inputs = r.i32in64();
  p.valid = r.boolean();
  return p;
}
}  // namespace

uint32_t crc32(const uint8_t* p, size_t n) {
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

std::vector<uint8_t> encodeCheckpoint(const Checkpoint& c) {
  StateWriter w;
  const EstimatorState& s = c.estimator;
  w.boolean(c.closed);
  w.i64(s.newest_us), w.i64(s.released_us);
  for (int i = 0; i < kNumStreams; ++i) w.i64(s.last_processed_us[static_cast<size_t>(i)]);
  for (int i = 0; i < kNumStreams; ++i) w.i64(s.last_seq[static_cast<size_t>(i)]);
  w.optEncoder(s.last_enc);
  w.i64(static_cast<int64_t>(s.last_poses.size()));
  for (const CartPose& p : s.last_poses) writePose(w, p);
  w.i64(static_cast<int64_t>(s.methods.size()));
  for (const auto& [name, bytes] : s.methods) w.str(name), w.bytes(bytes);
  w.i64(static_cast<int64_t>(c.output_seq.size()));
  for (const auto& [ch, seq] : c.output_seq) w.str(ch), w.i64(seq);
  w.i64(c.resumes);

  const std::vector<uint8_t>& payload = w.data();
  std::vector<uint8_t> out(kHeaderBytes);
  std::copy(kMagic, kMagic + 4, out.begin());
  putLe32(&out[4], kCheckpointVersion);
  putLe64(&out[8], payload.size());
  out.insert(out.end(), payload.begin(), payload.end());
  appendLe32(out, crc32(out.data(), out.size()));
  return out;
}

DecodedCheckpoint decodeCheckpoint(const uint8_t* p, size_t n) {
  DecodedCheckpoint d;
  if (n < kHeaderBytes + 4) return d.error = "truncated (" + std::to_string(n) + " bytes)", d;
  if (!std::equal(kMagic, kMagic + 4, p)) return d.error = "not a mocart estimator checkpoint (bad magic)", d;
  const uint32_t version = le32(p + 4);
  if (version != kCheckpointVersion) {
    d.error =
        "version " + std::to_string(version) + ", this estimator reads version " + std::to_string(kCheckpointVersion);
    return d;
  }
  const uint64_t len = le64(p + 8);
  if (len > n - kHeaderBytes - 4 || kHeaderBytes + len + 4 != n) {
    d.error = "truncated or oversized (" + std::to_string(n) + " bytes for a payload of " + std::to_string(len) + ")";
    return d;
  }
  const size_t body = kHeaderBytes + static_cast<size_t>(len);
  if (crc32(p, body) != le32(p + body)) return d.error = "checksum mismatch (corrupt)", d;

  StateReader r(p + kHeaderBytes, static_cast<size_t>(len));
  Checkpoint c;
  EstimatorState& s = c.estimator;
  c.closed = r.boolean();
  s.newest_us = r.i64(), s.released_us = r.i64();
  for (int i = 0; i < kNumStreams; ++i) s.last_processed_us[static_cast<size_t>(i)] = r.i64();
  for (int i = 0; i < kNumStreams; ++i) s.last_seq[static_cast<size_t>(i)] = r.i64();
  s.last_enc = r.optEncoder();
  s.last_poses.resize(r.count(kPoseBytes));
  for (CartPose& pose : s.last_poses) pose = readPose(r);
  s.methods.resize(r.count(16));
  for (auto& [name, bytes] : s.methods) name = r.str(), bytes = r.bytes();
  c.output_seq.resize(r.count(16));
  for (auto& [ch, seq] : c.output_seq) ch = r.str(), seq = r.i64();
  c.resumes = r.i64();
  if (!r.ok() || !r.atEnd()) return d.error = "malformed payload", d;
  d.checkpoint = std::move(c);
  return d;
}

std::string resumeRefusal(const EstimatorState& s, Stream stream, int64_t seq, int64_t time_us, double max_gap_s) {
  const auto i = static_cast<size_t>(stream);
  const std::string name = input(stream).name;
  constexpr int64_t kNone = std::numeric_limits<int64_t>::min();
  if (s.last_seq[i] != kNone && seq <= s.last_seq[i]) {
    return "the first " + name + " message has seq " + std::to_string(seq) + ", not after the checkpoint's " +
           std::to_string(s.last_seq[i]) + " (a new numbering: a new session or a restarted sensor)";
  }
  if (s.last_processed_us[i] != kNone && time_us <= s.last_processed_us[i]) {
    return "the first " + name + " message is stamped before the checkpoint's last one";
  }
  const double gap_s = usToSeconds(satSub(time_us, s.newest_us));
  if (!(gap_s <= max_gap_s)) {
    return "the first " + name + " message comes " + std::to_string(gap_s) + " s after the checkpoint's last input " +
           "(more than estimator.resume_max_gap_s = " + std::to_string(max_gap_s) + " s)";
  }
  return {};
}

}  // namespace mocart
