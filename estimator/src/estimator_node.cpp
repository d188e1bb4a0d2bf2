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
  const int64_t since = satSub(now, checkpointed_us_), every = secondsToUs(cfg_.checkpoint_interval_s);
  if (since < every) return false;
  // Taken when no lane holds an input: what a lane holds (fused waiting for the gyro sample of an encoder instant odom
  // already posed) is not in the checkpoint, so after a resume that lane's seq skip would come out short by as many
  // poses. If no such moment came within a second interval, it is taken anyway.
  return est_.held() == 0 || since >= satAdd(every, every);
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
  ++seq_gen_;  // the cached iterators into seq_ are gone
  for (const auto& [ch, n] : c.output_seq) seq_[ch] = n;
  markers_.resendLayout();
  resumed_ = true;
  resumes_ = c.resumes + 1;
  resume_gap_us_ = satSub(time_us, c.estimator.newest_us);
  checkpointed_us_ = est_.newestProcessedUs();
  resume_note_ = "resumed the session from the checkpoint: first input " + std::to_string(usToSeconds(resume_gap_us_)) +
                 " s after its last (resume " + std::to_string(resumes_) + " of this session)";
}

bool EstimatorNode::handle(std::string_view channel, const void* data, size_t len) {
  const InputInfo* input = inputByChannel(channel);
  if (!input) return true;
  decoded_.clear();
  const bool ok = decode(*input, channel, data, len, decoded_);
  pushDecoded(decoded_);
  return ok;
}

bool EstimatorNode::decode(std::string_view channel, const void* data, size_t len, std::vector<EstimatorInput>& out) {
  const InputInfo* input = inputByChannel(channel);
  return input ? decode(*input, channel, data, len, out) : true;
}

bool EstimatorNode::decode(const InputInfo& input, std::string_view channel, const void* data, size_t len,
                           std::vector<EstimatorInput>& out) {
  ++handled_;
  if (input.stream == Stream::kMocap) {
    const bool ok = mocap_.feedMocap(channel, data, len, [&](const StampedMocap& f) {
      out.emplace_back(std::in_place_index<static_cast<size_t>(Stream::kMocap)>, f.sample);
    });
    if (!ok) ++decode_errors_;
    return ok;
  }
  auto sample = decodeInput(input.stream, data, len);
  if (!sample) return ++decode_errors_, false;
  out.push_back(std::move(*sample));
  return true;
}

void EstimatorNode::pushDecoded(std::vector<EstimatorInput>& inputs) {
  last_input_ = {0, -1};
  last_inputs_.clear();
  for (EstimatorInput& in : inputs) push(std::move(in));
}

void EstimatorNode::estimateDecoded(std::vector<EstimatorInput>& inputs,
                                    const std::function<void(EstimatorOutputs&&)>& keep) {
  last_input_ = {0, -1};
  last_inputs_.clear();
  for (EstimatorInput& in : inputs) {
    EstimatorOutputs out = estimate(std::move(in));
    if (!out.empty() || !out.seq_skips.empty() || out.markers_seq_skip || out.vibration_seq_skip || out.session_start)
      keep(std::move(out));
  }
}

void EstimatorNode::push(EstimatorInput in) { emit(estimate(std::move(in))); }

EstimatorOutputs EstimatorNode::estimate(EstimatorInput in) {
  last_input_ = std::visit([](const auto& x) { return std::pair<int64_t, int64_t>{x.time_us, x.seq}; }, in);
  last_inputs_.push_back(last_input_);
  if (armed_) decideResume(streamOf(in), last_input_.second, last_input_.first);
  return est_.push(std::move(in));
}

void EstimatorNode::flush() { emit(est_.flush()); }

EstimatorOutputs EstimatorNode::finish(const Estimator::ForEach& forEach) {
  EstimatorOutputs out = est_.finish(forEach);
  emit(out);
  return out;
}

std::map<std::string, int64_t>::iterator EstimatorNode::output(const char* channel) {
  for (const auto& [name, it] : outputs_) {
    if (name == channel) return it;
  }
  const auto it = seq_.try_emplace(channel, 0).first;
  outputs_.emplace_back(channel, it);
  return it;
}

void EstimatorNode::emit(const EstimatorOutputs& out) {
  // Each output channel's name and counter are looked up once per channel, by the registry's pointer (a string
  // built and compared per message was most of emit's time), and every message is encoded into one reused buffer.
  if (outputs_gen_ != seq_gen_) outputs_.clear(), outputs_gen_ = seq_gen_;
  // After a resume: the outputs missed while the estimator was down show as a gap in each channel's numbering.
  for (const auto& [m, n] : out.seq_skips) output(poseChannel(m))->second += n;
  if (out.markers_seq_skip) output(channels::kMarkersWorldPoints)->second += out.markers_seq_skip;
  if (out.vibration_seq_skip) output(channels::kVibration)->second += out.vibration_seq_skip;
  if (!out.session_start) return emitRange(out, {}, {out.poses.size(), out.markers.size(), out.vibration.size()});
  // A new session: the previous one's last outputs, then every channel numbered from 0 again, as a fresh estimator.
  emitRange(out, {}, *out.session_start);
  seq_.clear();
  ++seq_gen_;
  outputs_.clear(), outputs_gen_ = seq_gen_;
  markers_.resendLayout();
  emitRange(out, *out.session_start, {out.poses.size(), out.markers.size(), out.vibration.size()});
}

void EstimatorNode::emitRange(const EstimatorOutputs& out, EstimatorOutputs::SessionStart from,
                              EstimatorOutputs::SessionStart to) {
  for (size_t i = from.poses; i < to.poses; ++i) {
    const CartPose& p = out.poses[i];
    const auto it = output(poseChannel(p.method));
    encodeInto(toLcm(p, it->second++), bytes_);
    publish_(it->first, bytes_, p.time_us);
    ++published_;
  }
  if (from.markers < to.markers) {
    const auto it = output(channels::kMarkersWorldPoints);
    const auto layout = output(channels::kMarkersWorldLayout);
    for (size_t i = from.markers; i < to.markers; ++i) {
      markers_.writeWorld(out.markers[i], it->second++, layout->second,
                          [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t t) {
                            publish_(ch, b, t);
                            ++published_;
                          });
    }
  }
  if (from.vibration < to.vibration) {
    const auto it = output(channels::kVibration);
    for (size_t i = from.vibration; i < to.vibration; ++i) {
      encodeInto(toLcm(out.vibration[i], it->second++), bytes_);
      publish_(it->first, bytes_, out.vibration[i].time_us);
      ++published_;
    }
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
  v.emplace_back("new_sessions", c.new_sessions);
  v.emplace_back("encoder_rebases", c.encoder_rebases);
  v.emplace_back("duplicates", c.duplicates);
  v.emplace_back("bad_values", c.bad_values);
  v.emplace_back("vibration_frames", c.vibration_frames);
  v.emplace_back("vibration_estimates", c.vibration_estimates);
  v.emplace_back("vibration_removed", c.vibration_removed);
  v.emplace_back("decode_errors", decode_errors_);
  v.emplace_back("mocap_layouts", mocap_.stream().layouts().layouts());
  v.emplace_back("mocap_without_layout", mocap_.stream().withoutLayout() + mocap_.stream().heldDropped());
  v.emplace_back("mocap_held_for_layout", static_cast<int64_t>(mocap_.stream().held()));
  v.emplace_back("markers_out_of_range", markers_.outOfRange());
  v.emplace_back("held_for_ordering", static_cast<int64_t>(est_.held()));
  v.emplace_back("resumes", resumes_);
  v.emplace_back("resume_gap_us", resume_gap_us_);
  v.emplace_back("checkpoints_written", checkpoints_written_);
  v.emplace_back("checkpoint_errors", checkpoint_errors_);
  for (auto& mc : est_.methodCounters()) v.push_back(std::move(mc));
  return v;
}

EstimatorNode::Losses EstimatorNode::losses() const {
  const EstimatorCounters c = est_.counters();
  Losses l;
  for (int s = 0; s < kNumStreams; ++s) {
    l.drops += c.out_of_order_dropped[s];
    l.seq_gaps += c.seq_gaps[s];
  }
  l.drops += c.duplicates;
  l.drops += mocap_.stream().withoutLayout() + mocap_.stream().heldDropped();  // frames whose layout never came
  return l;
}

}  // namespace mocart
