#include "mocart/core/estimator.hpp"

#include "mocart/core/geometry.hpp"
#include "mocart/core/safe_math.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>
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

Estimator::Estimator(EstimatorConfig c) : cfg_(std::move(c)), gate_(cfg_.gate) {
  for (const MethodInfo& m : methods()) {
    if (m.make) method_names_.push_back(m.name);
  }
  EstimatorOutputs none;
  startSession(none);
}

void Estimator::startSession(EstimatorOutputs& out) {
  // What the lanes still hold is the previous session's: processed into its last outputs first.
  for (Lane& l : lanes_) release(l, out, true);
  out.session_start = EstimatorOutputs::SessionStart{out.poses.size(), out.markers.size(), out.vibration.size()};
  methods_.clear();
  for (const MethodInfo& m : methods()) {
    if (m.make) methods_.push_back(m.make(cfg_));
  }
  resume_seq_.fill(kNever);
  last_seq_.fill(kNever);
  newest_us_ = kNever;
  skip_pending_.clear();
  markers_skip_pending_ = vibration_skip_pending_ = false;
  vibration_skip_ = 0;
  cur_stream_ = 0;
  cur_seq_ = 0;
  buildLanes();
}

void Estimator::buildLanes() {
  // Each method gets the inputs its registry row names. With the cameras' shake removed, every mocap frame is first
  // corrected with the gyro pose at its instant, so whatever uses mocap also waits for encoders and gyro; the markers
  // method's lane also gets mocap (it places MARKERS_WORLD). Methods with the same inputs share a lane.
  const bool shake = VibrationEstimator(cfg_.vibration, cfg_.fiducials).configured();
  const auto widen = [shake](InputSet in) {
    return static_cast<InputSet>((shake && (in & kMocapIn)) ? in | kEncodersIn | kGyroIn : in);
  };
  const MethodInfo* markers_row = methodInfo(cfg_.markers_method);
  const InputSet markers_in = widen(static_cast<InputSet>((markers_row ? markers_row->inputs : kAllInputs) | kMocapIn));
  InputSet expected = 0;
  for (int s = 0; s < kNumStreams; ++s) {
    if (cfg_.expected[s]) expected |= inputBit(static_cast<Stream>(s));
  }
  lanes_.clear();
  const auto laneFor = [&](InputSet in) -> Lane& {
    for (Lane& l : lanes_) {
      if (l.uses == in) return l;
    }
    Lane& l = lanes_.emplace_back();
    l.uses = in;
    l.waits = in & expected;
    l.complete.fill(Completeness{kNever, kNever, {}, {}, 0, 0});
    l.last_processed_us.fill(kNever);
    l.released_us = kNever;
    return l;
  };
  size_t i = 0;
  for (const MethodInfo& m : methods()) {
    if (!m.make) continue;
    InputSet in = m.inputs;
    if (m.id == cfg_.markers_method) in |= markers_in;
    laneFor(widen(in)).methods.push_back(i++);
  }
  laneFor(markers_in).markers = true;
  InputSet counted = 0;
  for (Lane& l : lanes_) {
    l.counts = l.uses & ~counted;
    counted |= l.uses;
    const MethodInfo* ref = shakeReference();
    if (!shake || !(l.uses & kMocapIn) || !ref) continue;
    l.vibration.emplace(cfg_.vibration, cfg_.fiducials);
    l.shake_reference = ref->id;
    bool has_ref = false;
    for (size_t k : l.methods) has_ref = has_ref || method_names_[k] == std::string_view(ref->name);
    if (!has_ref) l.helpers.push_back(ref->make(cfg_));
  }
}

size_t Estimator::held() const {
  // A message held by several lanes is one message.
  std::set<Key> keys;
  for (const Lane& l : lanes_) {
    for (const auto& [k, in] : l.queue) keys.insert(k);
  }
  return gate_.held() + keys.size();
}

bool Estimator::waitingFor(Stream s) const {
  if (gate_.held() > 0) return true;
  const int si = static_cast<int>(s);
  for (const Lane& l : lanes_) {
    if (l.queue.empty() || !(l.waits & inputBit(s))) continue;
    const int64_t t = std::get<0>(l.queue.begin()->first);
    if (l.complete[si].horizon(cfg_.period_margin) >= t) continue;  // not this stream's wait
    bool others = true;
    for (int o = 0; o < kNumStreams && others; ++o) {
      if (o != si && (l.waits & inputBit(static_cast<Stream>(o))) && l.complete[o].horizon(cfg_.period_margin) < t)
        others = false;
    }
    if (others) return true;
  }
  return false;
}

int64_t Estimator::newestProcessedUs() const {
  int64_t t = kNever;
  for (const Lane& l : lanes_) t = std::max(t, l.released_us);
  return t;
}

EstimatorOutputs Estimator::push(EstimatorInput in) {
  EstimatorOutputs out;
  const int s = static_cast<int>(streamOf(in));
  ++counters_.received[s];
  const int64_t t = timeOf(in), seq = seqOf(in);
  admitted_.clear();
  gate_.offer(s, t, seq, std::move(in), admitted_);
  for (auto& a : admitted_) {
    if (a.new_session) startSession(out);
    admit(std::move(a.item), a.restart, out);
  }
  return out;
}

void Estimator::admit(EstimatorInput in, bool restart, EstimatorOutputs& out) {
  const int s = static_cast<int>(streamOf(in));
  const InputSet bit = inputBit(static_cast<Stream>(s));
  const int64_t t = timeOf(in), seq = seqOf(in);
  const Key key{t, s, seq};
  Held held;
  bool dropped = false, duplicate = false, late = false;
  for (Lane& l : lanes_) {
    if (!(l.uses & bit)) continue;
    if (restart) {
      // A new numbering: completeness, gap counting and the stream's rate start over on it.
      l.complete[s] = Completeness{kNever, kNever, {}, {}, 0, 0};
    }
    if (t <= l.last_processed_us[s]) {
      // Not newer than what this stream already gave this lane's methods: a duplicate or an out-of-order sample.
      // Cumulative encoder counts lose nothing by this; a gyro or mocap sample is lost to these methods, counted.
      dropped = true;
      continue;
    }
    if (l.queue.count(key)) {
      duplicate = true;
      continue;
    }
    if (!held) {
      held = std::make_shared<const EstimatorInput>(std::move(in));
      if (t > newest_us_) newest_us_ = t;
    }
    markArrived(l.complete[s], seq, t);
    if (t < l.released_us) {
      // Behind this lane's time order but newer than its own stream: the late-input policy is to use it now rather
      // than lose it (a gyro increment or a foot speed then counts in the methods' next step).
      late = true;
      process(l, *held, restart, out);
      continue;
    }
    if (restart) l.restart_keys.insert(key);
    l.queue.emplace(key, held);
  }
  // Counted once, whatever the lanes did: a duplicate if a lane still held the message, else out of order.
  if (duplicate) {
    ++counters_.duplicates;
  } else if (dropped) {
    ++counters_.out_of_order_dropped[s];
  }
  if (late) ++counters_.late_processed[s];
  for (Lane& l : lanes_) release(l, out, false);
}

EstimatorCounters Estimator::counters() const {
  EstimatorCounters c = counters_;
  const auto& g = gate_.counters();
  c.quarantined = g.quarantined;
  c.restarts = g.restarts;
  c.time_jumps = g.time_jumps;
  c.new_sessions = g.new_sessions;
  c.duplicates += g.duplicates;
  return c;
}

EstimatorOutputs Estimator::flush() {
  EstimatorOutputs out;
  admitted_.clear();
  gate_.flush(admitted_);
  for (auto& a : admitted_) {
    if (a.new_session) startSession(out);
    admit(std::move(a.item), a.restart, out);
  }
  for (Lane& l : lanes_) release(l, out, true);
  return out;
}

EstimatorOutputs Estimator::finish(const ForEach& forEach) {
  // Each method's smoother works on its own history only: they may run side by side, their poses joined in order.
  std::vector<std::vector<CartPose>> each(methods_.size());
  const std::function<void(size_t)> piece = [&](size_t i) { methods_[i]->finish(each[i]); };
  if (forEach) {
    forEach(methods_.size(), piece);
  } else {
    for (size_t i = 0; i < methods_.size(); ++i) piece(i);
  }
  EstimatorOutputs out;
  size_t n = 0;
  for (const auto& e : each) n += e.size();
  out.poses.reserve(n);
  for (const auto& e : each) out.poses.insert(out.poses.end(), e.begin(), e.end());
  return out;
}

int64_t Estimator::Completeness::horizon(double margin) const {
  if (period_us <= 0 || complete_us == kNever) return complete_us;
  return satAdd(complete_us, static_cast<int64_t>(static_cast<double>(period_us) * (1.0 - margin)));
}

void Estimator::markArrived(Completeness& c, int64_t seq, int64_t t) {
  if (c.next_seq == kNever || seq == c.next_seq) {
    if (c.next_seq != kNever && c.ahead.empty() && c.complete_us != kNever && t > c.complete_us) {
      // The next message in order: one more interval of the stream's rate.
      c.intervals[static_cast<size_t>(c.n_intervals) % c.intervals.size()] = satSub(t, c.complete_us);
      ++c.n_intervals;
      if (c.n_intervals >= 4) {
        const size_t n = std::min(c.intervals.size(), static_cast<size_t>(c.n_intervals));
        c.period_us = *std::min_element(c.intervals.begin(), c.intervals.begin() + static_cast<ptrdiff_t>(n));
      }
    }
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

void Estimator::skipGapsUpTo(Lane& l, int64_t t) {
  // The window gave up waiting at instant t: sequence numbers still missing before it are lost.
  for (Completeness& c : l.complete) {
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

void Estimator::release(Lane& l, EstimatorOutputs& out, bool all) {
  const int64_t window_us = secondsToUs(cfg_.reorder_window_s);
  while (!l.queue.empty()) {
    auto it = l.queue.begin();
    const int64_t t = std::get<0>(it->first);
    // In time order once every input this lane waits for is complete up to this instant.
    bool ready = true;
    for (int s = 0; s < kNumStreams && ready; ++s) {
      if ((l.waits & inputBit(static_cast<Stream>(s))) && l.complete[s].horizon(cfg_.period_margin) < t) ready = false;
    }
    if (!ready && (all || satSub(newest_us_, t) > window_us)) {
      ready = true;
      skipGapsUpTo(l, t);
    }
    if (!ready) break;
    const Held in = std::move(it->second);
    const bool restart = l.restart_keys.erase(it->first) > 0;
    l.queue.erase(it);
    l.released_us = std::max(l.released_us, t);
    process(l, *in, restart, out);
  }
}

int32_t Estimator::staleBits(const Lane& l, int64_t now_us) const {
  // Only the inputs this pose's method waits for: a pose never says an input it does not use is stale.
  const int64_t timeout = secondsToUs(cfg_.stale_timeout_s);
  int32_t out = 0;
  for (int s = 0; s < kNumStreams; ++s) {
    if (!(l.waits & inputBit(static_cast<Stream>(s)))) continue;
    if (l.last_processed_us[s] == kNever || satSub(now_us, l.last_processed_us[s]) > timeout) {
      out |= kInputs[s].stale_bit;
    }
  }
  return out;
}

CartPose Estimator::poseAt(const Lane& l, Method m, int64_t t_us) const {
  CartPose none;
  none.method = m;
  const CartPose* found = nullptr;
  if (const auto it = l.last_pose.find(m); it != l.last_pose.end()) found = &it->second;
  if (const auto it = l.helper_pose.find(m); !found && it != l.helper_pose.end()) found = &it->second;
  const CartPose& p = found ? *found : none;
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

void Estimator::processEncoders(Lane& l, const EncoderSample& e, bool restart, EstimatorOutputs& out) {
  // Every lane with encoders makes the same decisions on the same counts; one of them counts them.
  const bool counts = l.counts & kEncodersIn;
  if (e.flags & EncoderSample::kFlagFaults) {  // a counter fault: its counts cannot be trusted
    if (counts) ++counters_.bad_values;
    return;
  }
  bool rebase = restart;
  if (!rebase && l.last_enc && !plausibleStep(*l.last_enc, e)) {
    // Counts that jump further than the cart can roll: junk, unless the jumps agree with each other (the counter
    // really was reset without telling), in which case odometry carries on from the new counts.
    if (counts) ++counters_.bad_values;
    l.rejected_run = l.rejected_enc && plausibleStep(*l.rejected_enc, e) ? l.rejected_run + 1 : 1;
    l.rejected_enc = e;
    if (l.rejected_run < cfg_.limits.rebase_after) return;
    rebase = true;
  }
  l.rejected_enc.reset();
  l.rejected_run = 0;
  rebase = rebase && l.last_enc;
  if (rebase && counts) ++counters_.encoder_rebases;
  l.last_enc = e;
  for (size_t k : l.methods) methods_[k]->encoders(e, rebase, produced_);
  for (auto& h : l.helpers) h->encoders(e, rebase, helped_);
  emitPoses(l, staleBits(l, e.time_us), out);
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
  s.released_us = newestProcessedUs();
  s.last_processed_us.fill(kNever);
  s.last_seq = last_seq_;
  std::map<Method, CartPose> poses;  // each method's pose from the lane that makes it (the newest copy)
  for (const Lane& l : lanes_) {
    for (int i = 0; i < kNumStreams; ++i)
      s.last_processed_us[i] = std::max(s.last_processed_us[i], l.last_processed_us[i]);
    if (l.last_enc && (!s.last_enc || l.last_enc->time_us > s.last_enc->time_us)) s.last_enc = l.last_enc;
    for (const auto& [m, p] : l.last_pose) {
      const auto it = poses.find(m);
      if (it == poses.end() || p.time_us > it->second.time_us) poses[m] = p;
    }
  }
  for (const auto& [m, p] : poses) s.last_poses.push_back(p);
  for (size_t i = 0; i < methods_.size(); ++i) {
    StateWriter w;
    methods_[i]->saveState(w);
    s.methods.emplace_back(method_names_[i], std::move(w.data()));
  }
  return s;
}

bool Estimator::resume(const EstimatorState& s) {
  const auto restore = [&s](const char* name, EstimationMethod& m) {
    for (const auto& [n, bytes] : s.methods) {
      if (n != name) continue;
      StateReader r(bytes);
      return m.restoreState(r) && r.atEnd();
    }
    return false;
  };
  // Into fresh method objects first: a state that does not fit leaves this estimator as it was.
  std::vector<std::unique_ptr<EstimationMethod>> fresh;
  for (const MethodInfo& m : methods()) {
    if (!m.make) continue;
    fresh.push_back(m.make(cfg_));
    if (!restore(m.name, *fresh.back())) return false;
  }
  methods_ = std::move(fresh);
  buildLanes();
  newest_us_ = s.newest_us;
  for (Lane& l : lanes_) {
    l.released_us = s.released_us;
    l.last_processed_us = s.last_processed_us;
    if (l.uses & kEncodersIn) l.last_enc = s.last_enc;
    for (const CartPose& p : s.last_poses) l.last_pose[p.method] = p;
    for (auto& h : l.helpers) {  // the method the shake is placed with continues as that method does
      const MethodInfo* ref = shakeReference();
      if (!ref || !restore(ref->name, *h)) return false;
      for (const CartPose& p : s.last_poses) {
        if (p.method == ref->id) l.helper_pose[p.method] = p;
      }
    }
  }
  last_seq_ = s.last_seq;
  resume_seq_ = s.last_seq;
  skip_pending_.clear();
  for (const MethodInfo& m : methods()) {
    if (!m.offline_only) skip_pending_.insert(m.id);
  }
  markers_skip_pending_ = true;
  vibration_skip_pending_ = true;
  return true;
}

void Estimator::emitPoses(Lane& l, int32_t stale, EstimatorOutputs& out) {
  for (CartPose& p : produced_) {
    if (!skip_pending_.empty() && skip_pending_.erase(p.method)) {
      out.seq_skips.emplace_back(p.method, missedSince(cur_stream_));
    }
    p.stale_inputs = stale;
    l.last_pose[p.method] = p;
    out.poses.push_back(p);
  }
  produced_.clear();
  for (const CartPose& p : helped_) l.helper_pose[p.method] = p;
  helped_.clear();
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

void Estimator::process(Lane& l, const EstimatorInput& in, bool restart, EstimatorOutputs& out) {
  const int s = static_cast<int>(streamOf(in));
  const int64_t t = timeOf(in);
  const int64_t seq = seqOf(in);
  if (l.counts & inputBit(static_cast<Stream>(s))) {
    // Gaps within one numbering; a step beyond max_seq_jump is a change of numbering (samples of an old numbering
    // still queued when a restart was admitted), never a gap.
    if (restart) last_seq_[s] = kNever;
    if (last_seq_[s] != kNever && seq > last_seq_[s]) {
      const int64_t step = satSub(seq, last_seq_[s]);
      if (step > 1 && step <= cfg_.gate.max_seq_jump) counters_.seq_gaps[s] = satAdd(counters_.seq_gaps[s], step - 1);
    }
    if (restart || seq > last_seq_[s]) last_seq_[s] = seq;
    ++counters_.processed[s];
  }
  if (restart) resume_seq_[static_cast<size_t>(s)] = kNever;  // a new numbering: nothing to count missed against
  cur_stream_ = s;
  cur_seq_ = seq;
  if (t > l.last_processed_us[s]) l.last_processed_us[s] = t;

  if (const auto* e = std::get_if<EncoderSample>(&in)) {
    processEncoders(l, *e, restart, out);
  } else if (const auto* g = std::get_if<GyroSample>(&in)) {
    const double max_rate = cfg_.limits.max_yaw_rate_radps;
    const bool absurd = std::abs(g->yaw_rate_radps) > max_rate ||
                        (std::isfinite(g->delta_angle_rad) && std::abs(g->delta_angle_rad) > max_rate * g->dt_s);
    bool used = !absurd;
    if (!absurd) {
      for (size_t k : l.methods) used = methods_[k]->gyro(*g) && used;
      for (auto& h : l.helpers) h->gyro(*g);
    }
    if (!used && (l.counts & kGyroIn)) ++counters_.bad_values;
  } else if (const auto* f = std::get_if<MocapFrame>(&in)) {
    processMocap(l, *f, out);
  } else {
    // An input added to the registry beyond the paper's three: its methods know what to do with it.
    for (size_t k : l.methods) methods_[k]->input(in, produced_);
    emitPoses(l, staleBits(l, t), out);
  }
}

void Estimator::processMocap(Lane& l, const MocapFrame& frame, EstimatorOutputs& out) {
  const int s = static_cast<int>(Stream::kMocap);
  const int64_t t = frame.time_us;
  const bool counts = l.counts & kMocapIn;
  const MocapFrame* f = &frame;
  // Markers with non-finite or absurd positions are counted and treated as not seen.
  const double range = cfg_.limits.max_marker_range_m;
  auto bad = [range](const Marker& m) { return m.visible && !(m.p_m.allFinite() && m.p_m.norm() <= range); };
  std::optional<MocapFrame> cleaned;
  for (size_t i = 0; i < f->markers.size(); ++i) {
    if (!bad(f->markers[i])) continue;
    if (counts) ++counters_.bad_values;
    if (!cleaned) cleaned = *f;
    cleaned->markers[i].visible = false;
    cleaned->markers[i].p_m = Eigen::Vector3d::Constant(kNaN);
  }
  if (cleaned) f = &*cleaned;
  // The cameras' shake, from the reference markers in view placed with a pose before this frame: removed from the
  // frame the methods see and MARKERS_WORLD places (docs/vibration_removal.md). Every lane with mocap does the same
  // on the same frames; the markers lane reports it.
  if (l.markers && vibration_skip_pending_) {  // the first mocap frame after a resume: the frames missed since then
    vibration_skip_pending_ = false;
    vibration_skip_ = missedSince(s);
  }
  if (l.vibration) {
    // The references are placed with the shake reference method's pose (the gyro method's: encoder distance and
    // gyro heading, it never jumps and stands still when the cart does) once it is valid, before that with the
    // markers method's; a change of source starts the references' fits over.
    const CartPose ref = poseAt(l, l.shake_reference, t);
    const CartPose vpose = ref.valid ? ref : poseAt(l, cfg_.markers_method, t);
    if (vpose.valid && vpose.method != l.vibration_method) l.vibration->reset(), l.vibration_method = vpose.method;
    if (auto v = l.vibration->update(*f, vpose)) {
      v->applied = v->valid && cfg_.vibration.enabled;
      if (v->applied) {
        if (!cleaned) cleaned = *f;
        removeVibration(*cleaned, v->offset_m);
        f = &*cleaned;
      }
      if (l.markers) {
        ++counters_.vibration_frames;
        if (v->valid) ++counters_.vibration_estimates;
        if (v->applied) ++counters_.vibration_removed;
        out.vibration_seq_skip = std::exchange(vibration_skip_, 0);
        out.vibration.push_back(*v);
      }
    }
  }
  for (size_t k : l.methods) methods_[k]->mocap(*f, produced_);
  const int32_t stale = staleBits(l, t);
  emitPoses(l, stale, out);
  if (!l.markers) return;

  if (markers_skip_pending_) {
    markers_skip_pending_ = false;
    out.markers_seq_skip = missedSince(s);
  }
  WorldMarkers wm;
  wm.time_us = t;
  wm.frame_number = f->frame_number;
  wm.layout_id = f->layout_id;
  wm.method = cfg_.markers_method;
  wm.cart = poseAt(l, cfg_.markers_method, t);
  wm.cart.stale_inputs = stale;
  wm.markers.reserve(f->markers.size());
  const CartToWorld to_world(wm.cart.x_m, wm.cart.y_m, wm.cart.yaw_rad);
  for (const Marker& m : f->markers) {
    Marker w = m;
    if (m.visible && m.p_m.allFinite()) {
      w.p_m = to_world(m.p_m);
    } else {
      w.visible = false;
      w.p_m = Eigen::Vector3d::Constant(kNaN);
    }
    wm.markers.push_back(std::move(w));
  }
  out.markers.push_back(std::move(wm));
}

}  // namespace mocart
