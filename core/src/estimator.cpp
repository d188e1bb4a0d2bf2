#include "mocart/core/estimator.hpp"

#include "mocart/core/geometry.hpp"
#include "mocart/core/safe_math.hpp"

#include <cmath>
#include <limits>
#include <utility>

namespace mocart {

namespace {
constexpr int64_t kNever = std::numeric_limits<int64_t>::min();

int64_t timeOf(const EstimatorInput& in) {
  return std::visit([](const auto& s) { return s.time_us; }, in);
}
int64_t seqOf(const EstimatorInput& in) {
  return std::visit([](const auto& s) { return s.seq; }, in);
}
}  // namespace

int64_t EstimatorCounters::total_dropped() const {
  int64_t n = duplicates;
  for (int64_t v : out_of_order_dropped) n += v;
  return n;
}

Estimator::Estimator(EstimatorConfig c)
    : cfg_(std::move(c)), gate_(cfg_.gate), vibration_(cfg_.vibration, cfg_.fiducials) {
  for (const MethodInfo& m : methods()) {
    if (m.make) methods_.push_back(m.make(cfg_)), method_names_.push_back(m.name);
  }
  complete_.fill(Completeness{kNever, kNever, {}});
  resume_seq_.fill(kNever);
  last_processed_us_.fill(kNever);
  last_seq_.fill(kNever);
  newest_us_ = kNever;
  released_us_ = kNever;
}

EstimatorOutputs Estimator::push(EstimatorInput in) {
  EstimatorOutputs out;
  const int s = static_cast<int>(streamOf(in));
  ++counters_.received[s];
  const int64_t t = timeOf(in), seq = seqOf(in);
  admitted_.clear();
  gate_.offer(s, t, seq, std::move(in), admitted_);
  for (auto& a : admitted_) admit(std::move(a.item), a.restart, out);
  return out;
}

void Estimator::admit(EstimatorInput in, bool restart, EstimatorOutputs& out) {
  const int s = static_cast<int>(streamOf(in));
  const int64_t t = timeOf(in);
  if (restart) {
    // A new numbering: completeness and gap counting start over on it.
    complete_[s].next_seq = kNever;
    complete_[s].ahead.clear();
  }
  if (t <= last_processed_us_[s]) {
    // Not newer than what this stream already gave: a duplicate or an out-of-order sample. Cumulative encoder
    // counts lose nothing by this; a gyro or mocap sample is lost and counted.
    ++counters_.out_of_order_dropped[s];
    return;
  }
  const Key key{t, s, seqOf(in)};
  if (queue_.count(key)) {
    ++counters_.duplicates;
    return;
  }
  markArrived(s, seqOf(in), t);
  if (t > newest_us_) newest_us_ = t;
  if (t < released_us_) {
    // Behind the time order but newer than its own stream: process now rather than lose it.
    ++counters_.late_processed[s];
    process(in, restart, out);
    return;
  }
  if (restart) restart_keys_.insert(key);
  queue_.emplace(key, std::move(in));
  release(out, false);
}

EstimatorCounters Estimator::counters() const {
  EstimatorCounters c = counters_;
  const auto& g = gate_.counters();
  c.quarantined = g.quarantined;
  c.restarts = g.restarts;
  c.time_jumps = g.time_jumps;
  c.duplicates += g.duplicates;
  return c;
}

EstimatorOutputs Estimator::flush() {
  EstimatorOutputs out;
  admitted_.clear();
  gate_.flush(admitted_);
  for (auto& a : admitted_) admit(std::move(a.item), a.restart, out);
  release(out, true);
  return out;
}

EstimatorOutputs Estimator::finish() {
  EstimatorOutputs out;
  for (auto& m : methods_) m->finish(out.poses);
  return out;
}

void Estimator::markArrived(int s, int64_t seq, int64_t t) {
  Completeness& c = complete_[s];
  if (c.next_seq == kNever || seq == c.next_seq) {
    c.next_seq = satAdd(seq, 1);
    c.complete_us = std::max(c.complete_us, t);
    for (auto it = c.ahead.find(c.next_seq); it != c.ahead.end(); it = c.ahead.find(c.next_seq)) {
      c.complete_us = std::max(c.complete_us, it->second);
      c.ahead.erase(it);
      ++c.next_seq;
    }
  } else if (seq > c.next_seq) {
    c.ahead[seq] = t;
  }
}

void Estimator::skipGapsUpTo(int64_t t) {
  // The window gave up waiting at instant t: sequence numbers still missing before it are lost.
  for (Completeness& c : complete_) {
    while (!c.ahead.empty() && c.ahead.begin()->second <= t) {
      const auto it = c.ahead.begin();
      c.next_seq = satAdd(it->first, 1);
      c.complete_us = std::max(c.complete_us, it->second);
      c.ahead.erase(it);
      for (auto nx = c.ahead.find(c.next_seq); nx != c.ahead.end(); nx = c.ahead.find(c.next_seq)) {
        c.complete_us = std::max(c.complete_us, nx->second);
        c.ahead.erase(nx);
        ++c.next_seq;
      }
    }
  }
}

void Estimator::release(EstimatorOutputs& out, bool all) {
  const int64_t window_us = secondsToUs(cfg_.reorder_window_s);
  while (!queue_.empty()) {
    auto it = queue_.begin();
    const int64_t t = std::get<0>(it->first);
    // In time order once every expected input is complete up to this instant.
    bool ready = true;
    for (int s = 0; s < kNumStreams; ++s) {
      if (cfg_.expected[s] && complete_[s].complete_us < t) ready = false;
    }
    if (!ready && (all || satSub(newest_us_, t) > window_us)) {
      ready = true;
      skipGapsUpTo(t);
    }
    if (!ready) break;
    EstimatorInput in = std::move(it->second);
    const bool restart = restart_keys_.erase(it->first) > 0;
    queue_.erase(it);
    released_us_ = std::max(released_us_, t);
    process(in, restart, out);
  }
}

int32_t Estimator::staleBits(int64_t now_us) const {
  const int64_t timeout = secondsToUs(cfg_.stale_timeout_s);
  int32_t out = 0;
  for (int s = 0; s < kNumStreams; ++s) {
    if (!cfg_.expected[s]) continue;
    if (last_processed_us_[s] == kNever || satSub(now_us, last_processed_us_[s]) > timeout) out |= kInputs[s].stale_bit;
  }
  return out;
}

CartPose Estimator::poseAt(Method m, int64_t t_us) const {
  CartPose none;
  none.method = m;
  const auto it = last_pose_.find(m);
  const CartPose& p = it == last_pose_.end() ? none : it->second;
  // Carry the last pose to the requested instant with its own speed and yaw rate (at most one input period).
  CartPose q = p;
  const double dt = usToSeconds(satSub(t_us, p.time_us));
  if (p.valid && dt > 0.0 && dt < cfg_.stale_timeout_s) {
    const double mid = p.yaw_rad + 0.5 * p.yaw_rate_radps * dt;
    q.x_m += p.forward_speed_mps * dt * std::cos(mid);
    q.y_m += p.forward_speed_mps * dt * std::sin(mid);
    q.yaw_rad += p.yaw_rate_radps * dt;
    q.distance_m += p.forward_speed_mps * dt;
  }
  q.time_us = t_us;
  return q;
}

bool Estimator::plausibleStep(const EncoderSample& a, const EncoderSample& b) const {
  // Each wheel at most max_speed over the interval, plus one wheel revolution of slack for quantisation and jitter.
  const double dt = std::max(0.0, usToSeconds(satSub(b.time_us, a.time_us)));
  const WheelTravel w =
      wheelTravel(satSub(b.left_count, a.left_count), satSub(b.right_count, a.right_count), cfg_.wheels);
  const double limit =
      cfg_.limits.max_speed_mps * dt + kPi * std::max(cfg_.wheels.left_diameter_m, cfg_.wheels.right_diameter_m);
  return std::abs(w.left_m) <= limit && std::abs(w.right_m) <= limit;
}

void Estimator::processEncoders(const EncoderSample& e, bool restart, EstimatorOutputs& out) {
  if (e.flags & EncoderSample::kFlagFaults) {  // a counter fault: its counts cannot be trusted
    ++counters_.bad_values;
    return;
  }
  bool rebase = restart;
  if (!rebase && last_enc_ && !plausibleStep(*last_enc_, e)) {
    // Counts that jump further than the cart can roll: junk, unless the jumps agree with each other (the counter
    // really was reset without telling), in which case odometry carries on from the new counts.
    ++counters_.bad_values;
    rejected_run_ = rejected_enc_ && plausibleStep(*rejected_enc_, e) ? rejected_run_ + 1 : 1;
    rejected_enc_ = e;
    if (rejected_run_ < cfg_.limits.rebase_after) return;
    rebase = true;
  }
  rejected_enc_.reset();
  rejected_run_ = 0;
  rebase = rebase && last_enc_;
  if (rebase) ++counters_.encoder_rebases;
  last_enc_ = e;
  for (auto& m : methods_) m->encoders(e, rebase, produced_);
  emitPoses(staleBits(e.time_us), out);
}

int64_t Estimator::missedSince(int s) const {
  const int64_t last = resume_seq_[static_cast<size_t>(s)];
  if (last == kNever || cur_seq_ <= last) return 0;
  // cur_seq_ passed the input gate (a lone wild number never does), so the difference is the messages missed.
  return satSub(satSub(cur_seq_, last), 1);
}

EstimatorState Estimator::checkpoint() const {
  EstimatorState s;
  s.newest_us = newest_us_;
  s.released_us = released_us_;
  s.last_processed_us = last_processed_us_;
  s.last_seq = last_seq_;
  s.last_enc = last_enc_;
  for (const auto& [m, p] : last_pose_) s.last_poses.push_back(p);
  for (size_t i = 0; i < methods_.size(); ++i) {
    StateWriter w;
    methods_[i]->saveState(w);
    s.methods.emplace_back(method_names_[i], std::move(w.data()));
  }
  return s;
}

bool Estimator::resume(const EstimatorState& s) {
  // Into fresh method objects first: a state that does not fit leaves this estimator as it was.
  std::vector<std::unique_ptr<EstimationMethod>> fresh;
  for (const MethodInfo& m : methods()) {
    if (!m.make) continue;
    fresh.push_back(m.make(cfg_));
    bool found = false;
    for (const auto& [name, bytes] : s.methods) {
      if (name != m.name) continue;
      StateReader r(bytes);
      if (!fresh.back()->restoreState(r) || !r.atEnd()) return false;
      found = true;
    }
    if (!found) return false;
  }
  methods_ = std::move(fresh);
  newest_us_ = s.newest_us;
  released_us_ = s.released_us;
  last_processed_us_ = s.last_processed_us;
  last_seq_ = s.last_seq;
  last_enc_ = s.last_enc;
  last_pose_.clear();
  for (const CartPose& p : s.last_poses) last_pose_[p.method] = p;
  resume_seq_ = s.last_seq;
  skip_pending_.clear();
  for (const MethodInfo& m : methods()) {
    if (!m.offline_only) skip_pending_.insert(m.id);
  }
  markers_skip_pending_ = true;
  vibration_skip_pending_ = true;
  vibration_.reset();  // not in the checkpoint: the references' fits warm up again
  return true;
}

void Estimator::emitPoses(int32_t stale, EstimatorOutputs& out) {
  for (CartPose& p : produced_) {
    if (!skip_pending_.empty() && skip_pending_.erase(p.method)) {
      out.seq_skips.emplace_back(p.method, missedSince(cur_stream_));
    }
    p.stale_inputs = stale;
    last_pose_[p.method] = p;
    out.poses.push_back(p);
  }
  produced_.clear();
}

NamedCounters Estimator::methodCounters() const {
  NamedCounters c;
  for (const auto& m : methods_) m->counters(c);
  return c;
}

NamedCounters Estimator::methodGauges() const {
  NamedCounters g;
  for (const auto& m : methods_) m->gauges(g);
  return g;
}

void Estimator::process(const EstimatorInput& in, bool restart, EstimatorOutputs& out) {
  const int s = static_cast<int>(streamOf(in));
  const int64_t t = timeOf(in);
  const int64_t seq = seqOf(in);
  // Gaps within one numbering; a step beyond max_seq_jump is a change of numbering (samples of an old numbering
  // still queued when a restart was admitted), never a gap.
  if (restart) last_seq_[s] = kNever;
  if (last_seq_[s] != kNever && seq > last_seq_[s]) {
    const int64_t step = satSub(seq, last_seq_[s]);
    if (step > 1 && step <= cfg_.gate.max_seq_jump) counters_.seq_gaps[s] = satAdd(counters_.seq_gaps[s], step - 1);
  }
  if (restart || seq > last_seq_[s]) last_seq_[s] = seq;
  if (restart) resume_seq_[static_cast<size_t>(s)] = kNever;  // a new numbering: nothing to count missed against
  cur_stream_ = s;
  cur_seq_ = seq;
  if (t > last_processed_us_[s]) last_processed_us_[s] = t;
  ++counters_.processed[s];

  if (const auto* e = std::get_if<EncoderSample>(&in)) {
    processEncoders(*e, restart, out);
  } else if (const auto* g = std::get_if<GyroSample>(&in)) {
    const double max_rate = cfg_.limits.max_yaw_rate_radps;
    const bool absurd = std::abs(g->yaw_rate_radps) > max_rate ||
                        (std::isfinite(g->delta_angle_rad) && std::abs(g->delta_angle_rad) > max_rate * g->dt_s);
    bool used = !absurd;
    if (!absurd) {
      for (auto& m : methods_) used = m->gyro(*g) && used;
    }
    if (!used) ++counters_.bad_values;
  } else if (const auto* f = std::get_if<MocapFrame>(&in)) {
    // Markers with non-finite or absurd positions are counted and treated as not seen.
    const double range = cfg_.limits.max_marker_range_m;
    auto bad = [range](const Marker& m) { return m.visible && !(m.p_m.allFinite() && m.p_m.norm() <= range); };
    std::optional<MocapFrame> cleaned;
    for (size_t i = 0; i < f->markers.size(); ++i) {
      if (!bad(f->markers[i])) continue;
      ++counters_.bad_values;
      if (!cleaned) cleaned = *f;
      cleaned->markers[i].visible = false;
      cleaned->markers[i].p_m = Eigen::Vector3d::Constant(kNaN);
    }
    if (cleaned) f = &*cleaned;
    // The cameras' shake, from the reference markers in view placed with a pose before this frame: removed from the
    // frame the methods see and MARKERS_WORLD places (docs/vibration_removal.md).
    if (vibration_skip_pending_) {  // the first mocap frame after a resume: the frames missed since the checkpoint
      vibration_skip_pending_ = false;
      vibration_skip_ = missedSince(s);
    }
    if (vibration_.configured()) {
      // The references are placed with the gyro method's pose (encoder distance and gyro heading: it never jumps,
      // and stands still when the cart does) once it is valid, before that with the markers method's; a change of
      // source starts the references' fits over.
      const CartPose gyro = poseAt(Method::kGyro, t);
      const CartPose vpose = gyro.valid ? gyro : poseAt(cfg_.markers_method, t);
      if (vpose.valid && vpose.method != vibration_method_) vibration_.reset(), vibration_method_ = vpose.method;
      if (auto v = vibration_.update(*f, vpose)) {
        v->applied = v->valid && cfg_.vibration.enabled;
        ++counters_.vibration_frames;
        if (v->valid) ++counters_.vibration_estimates;
        if (v->applied) {
          ++counters_.vibration_removed;
          if (!cleaned) cleaned = *f;
          removeVibration(*cleaned, v->offset_m);
          f = &*cleaned;
        }
        out.vibration_seq_skip = std::exchange(vibration_skip_, 0);
        out.vibration.push_back(*v);
      }
    }
    for (auto& m : methods_) m->mocap(*f, produced_);
    const int32_t stale = staleBits(t);
    emitPoses(stale, out);

    if (markers_skip_pending_) {
      markers_skip_pending_ = false;
      out.markers_seq_skip = missedSince(s);
    }
    WorldMarkers wm;
    wm.time_us = t;
    wm.frame_number = f->frame_number;
    wm.method = cfg_.markers_method;
    wm.cart = poseAt(cfg_.markers_method, t);
    wm.cart.stale_inputs = stale;
    wm.markers.reserve(f->markers.size());
    for (const Marker& m : f->markers) {
      Marker w = m;
      if (m.visible && m.p_m.allFinite()) {
        w.p_m = cartToWorld(wm.cart.x_m, wm.cart.y_m, wm.cart.yaw_rad, m.p_m);
      } else {
        w.visible = false;
        w.p_m = Eigen::Vector3d::Constant(kNaN);
      }
      wm.markers.push_back(std::move(w));
    }
    out.markers.push_back(std::move(wm));
  } else {
    // An input added to the registry beyond the paper's three: its methods know what to do with it.
    for (auto& m : methods_) m->input(in, produced_);
    emitPoses(staleBits(t), out);
  }
}

}  // namespace mocart
