#include "mocart/estimator_node.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"

#include <cstring>

namespace mocart {

EstimatorNode::EstimatorNode(EstimatorConfig cfg, Publish publish)
    : est_(std::move(cfg)), publish_(std::move(publish)) {}

bool EstimatorNode::handle(const std::string& channel, const void* data, size_t len) {
  const char* c = channel.c_str();
  if (!channels::isSensorChannel(c)) return true;
  ++handled_;
  last_input_ = {0, -1};
  EstimatorOutputs out;
  if (!std::strcmp(c, channels::kEncoders)) {
    auto m = decode<encoders_t>(data, len);
    if (!m) return ++decode_errors_, false;
    last_input_ = {m->utime, m->seq};
    out = est_.push(fromLcm(*m));
  } else if (!std::strcmp(c, channels::kGyro)) {
    auto m = decode<gyro_t>(data, len);
    if (!m) return ++decode_errors_, false;
    last_input_ = {m->utime, m->seq};
    out = est_.push(fromLcm(*m));
  } else {
    auto m = decode<mocap_frame_t>(data, len);
    if (!m) return ++decode_errors_, false;
    last_input_ = {m->utime, m->seq};
    out = est_.push(fromLcm(*m));
  }
  emit(out);
  return true;
}

void EstimatorNode::flush() { emit(est_.flush()); }

void EstimatorNode::emit(const EstimatorOutputs& out) {
  for (const CartPose& p : out.poses) {
    const char* ch = poseChannel(p.method);
    publish_(ch, encode(toLcm(p, seq_[ch]++)), p.time_us);
    ++published_;
  }
  for (const WorldMarkers& w : out.markers) {
    publish_(channels::kMarkersWorld, encode(toLcm(w, seq_[channels::kMarkersWorld]++)), w.time_us);
    ++published_;
  }
}

std::vector<std::pair<std::string, int64_t>> EstimatorNode::counters() const {
  std::vector<std::pair<std::string, int64_t>> v;
  const EstimatorCounters c = est_.counters();
  for (int s = 0; s < kNumStreams; ++s) {
    const std::string n = streamName(static_cast<Stream>(s));
    v.emplace_back("received_" + n, c.received[s]);
    v.emplace_back("processed_" + n, c.processed[s]);
    v.emplace_back("out_of_order_dropped_" + n, c.out_of_order_dropped[s]);
    v.emplace_back("late_processed_" + n, c.late_processed[s]);
    v.emplace_back("seq_gaps_" + n, c.seq_gaps[s]);
    v.emplace_back("quarantined_" + n, c.quarantined[s]);
    v.emplace_back("restarts_" + n, c.restarts[s]);
  }
  v.emplace_back("time_jumps", c.time_jumps);
  v.emplace_back("encoder_rebases", c.encoder_rebases);
  v.emplace_back("duplicates", c.duplicates);
  v.emplace_back("bad_values", c.bad_values);
  v.emplace_back("decode_errors", decode_errors_);
  v.emplace_back("held_for_ordering", static_cast<int64_t>(est_.held()));
  const FootCounters& f = est_.footCounters();
  v.emplace_back("foot_frames_without_stance", f.frames_without_stance);
  v.emplace_back("foot_gated", f.gated);
  v.emplace_back("foot_reacquired", f.reacquired);
  v.emplace_back("foot_stance_corrected", f.stance_corrected);
  v.emplace_back("foot_frame_gaps", f.frame_gaps);
  v.emplace_back("gyro_bias_ready", est_.gyroBiasReady() ? 1 : 0);
  return v;
}

}  // namespace mocart
