#include "mocart/estimator_node.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"

#include "mocart/core/safe_math.hpp"

#include <limits>
#include <string>
#include <variant>

namespace mocart {

EstimatorNode::EstimatorNode(EstimatorConfig cfg, Publish publish)
    : cfg_(cfg), est_(std::move(cfg)), publish_(std::move(publish)), checkpointed_us_(est_.newestProcessedUs()) {}

Checkpoint EstimatorNode::checkpoint() const {
  Checkpoint c;
  c.estimator = est_.checkpoint();
  for (const auto& [ch, seq] : seq_) c.output_seq.emplace_back(ch, seq);
  c.resumes = resumes_;
  return c;
}

void EstimatorNode::armResume(Checkpoint c) {
  if (c.closed) {
    resume_note_ = "checkpoint closed by a clean stop: a new session, starting fresh";
    return;
  }
  armed_ = std::move(c);
}

bool EstimatorNode::checkpointDue() const {
  const int64_t now = est_.newestProcessedUs();
  if (now == std::numeric_limits<int64_t>::min()) return false;
  if (checkpointed_us_ == std::numeric_limits<int64_t>::min()) return true;
  return satSub(now, checkpointed_us_) >= secondsToUs(cfg_.checkpoint_interval_s);
}

void EstimatorNode::decideResume(Stream stream, int64_t seq, int64_t time_us) {
  Checkpoint c = std::move(*armed_);
  armed_.reset();
  const std::string why = resumeRefusal(c.estimator, stream, seq, time_us, cfg_.resume_max_gap_s);
  if (!why.empty()) {
    resume_note_ = "not resuming the checkpoint, starting fresh: " + why;
    return;
  }
  if (!est_.resume(c.estimator)) {
    ++checkpoint_errors_;
    resume_note_ = "not resuming the checkpoint, starting fresh: a method's state does not fit this build";
    return;
  }
  seq_.clear();
  for (const auto& [ch, n] : c.output_seq) seq_[ch] = n;
  resumed_ = true;
  resumes_ = c.resumes + 1;
  resume_gap_us_ = satSub(time_us, c.estimator.newest_us);
  checkpointed_us_ = est_.newestProcessedUs();
  resume_note_ = "resumed the session from the checkpoint: first input " + std::to_string(usToSeconds(resume_gap_us_)) +
                 " s after its last (resume " + std::to_string(resumes_) + " of this session)";
}

bool EstimatorNode::handle(const std::string& channel, const void* data, size_t len) {
  const InputInfo* input = inputByChannel(channel);
  if (!input) return true;
  ++handled_;
  last_input_ = {0, -1};
  auto sample = decodeInput(input->stream, data, len);
  if (!sample) return ++decode_errors_, false;
  last_input_ = std::visit([](const auto& x) { return std::pair<int64_t, int64_t>{x.time_us, x.seq}; }, *sample);
  if (armed_) decideResume(input->stream, last_input_.second, last_input_.first);
  emit(est_.push(std::move(*sample)));
  return true;
}

void EstimatorNode::flush() { emit(est_.flush()); }

EstimatorOutputs EstimatorNode::finish() {
  EstimatorOutputs out = est_.finish();
  emit(out);
  return out;
}

void EstimatorNode::emit(const EstimatorOutputs& out) {
  // After a resume: the outputs missed while the estimator was down show as a gap in each channel's numbering.
  for (const auto& [m, n] : out.seq_skips) seq_[poseChannel(m)] += n;
  if (out.markers_seq_skip) seq_[channels::kMarkersWorld] += out.markers_seq_skip;
  if (out.vibration_seq_skip) seq_[channels::kVibration] += out.vibration_seq_skip;
  for (const CartPose& p : out.poses) {
    const char* ch = poseChannel(p.method);
    publish_(ch, encode(toLcm(p, seq_[ch]++)), p.time_us);
    ++published_;
  }
  for (const WorldMarkers& w : out.markers) {
    publish_(channels::kMarkersWorld, encode(toLcm(w, seq_[channels::kMarkersWorld]++)), w.time_us);
    ++published_;
  }
  for (const VibrationEstimate& v : out.vibration) {
    publish_(channels::kVibration, encode(toLcm(v, seq_[channels::kVibration]++)), v.time_us);
    ++published_;
  }
}

std::vector<std::pair<std::string, int64_t>> EstimatorNode::counters() const {
  std::vector<std::pair<std::string, int64_t>> v;
  const EstimatorCounters c = est_.counters();
  for (int s = 0; s < kNumStreams; ++s) {
    const std::string n = kInputs[s].name;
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
  v.emplace_back("vibration_frames", c.vibration_frames);
  v.emplace_back("vibration_estimates", c.vibration_estimates);
  v.emplace_back("vibration_removed", c.vibration_removed);
  v.emplace_back("decode_errors", decode_errors_);
  v.emplace_back("held_for_ordering", static_cast<int64_t>(est_.held()));
  v.emplace_back("resumes", resumes_);
  v.emplace_back("resume_gap_us", resume_gap_us_);
  v.emplace_back("checkpoints_written", checkpoints_written_);
  v.emplace_back("checkpoint_errors", checkpoint_errors_);
  for (auto& mc : est_.methodCounters()) v.push_back(std::move(mc));
  return v;
}

}  // namespace mocart
