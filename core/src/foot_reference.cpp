#include "mocart/core/foot_reference.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/core/rts.hpp"

#include <algorithm>

#include <cmath>

namespace mocart {

namespace {

Foot otherFoot(Foot stance) { return stance == Foot::kLeft ? Foot::kRight : Foot::kLeft; }

/// CartPose::covariance is (x, y, yaw) row-major: the slot of a diagonal element.
enum PoseCovarianceSlot : int { kCovXX = 0, kCovYY = 4, kCovYawYaw = 8 };

}  // namespace

FootReferenced::FootReferenced(FootConfig c)
    : cfg_(std::move(c)), left_labels_(cfg_.left_markers), right_labels_(cfg_.right_markers), kf_(cfg_.kalman) {}

FootReferenced::FootObservation FootReferenced::observe(const MocapFrame& f, MarkerLabels& labels) {
  FootObservation o;
  o.markers_m.assign(labels.size(), Eigen::Vector3d::Constant(kNaN));
  const std::vector<int>& slot = labels.resolve(f);
  for (size_t i = 0; i < f.markers.size(); ++i) {
    const Marker& m = f.markers[i];
    if (slot[i] < 0 || !m.visible || !m.p_m.allFinite()) continue;
    o.markers_m[static_cast<size_t>(slot[i])] = m.p_m;
    if (!(m.p_m.z() >= o.lowest_z_m)) o.lowest_z_m = m.p_m.z();  // NaN-safe min
  }
  return o;
}

std::optional<FootReferenced::FootMotion> FootReferenced::footMotion(const FootObservation& prev,
                                                                     const FootObservation& cur, double dt_s) {
  // A real foot rolls (heel strike to foot flat to toe-off): the marker nearest the floor is the one at the contact,
  // still in the world. How far the other markers' velocities (3-D) are from the contact marker's tells a rolling
  // foot from a flat, planted one (the cart's vibration moves every marker alike and cancels).
  int contact = -1;
  for (size_t i = 0; i < cur.markers_m.size() && i < prev.markers_m.size(); ++i) {
    if (!cur.markers_m[i].allFinite() || !prev.markers_m[i].allFinite()) continue;
    if (contact < 0 || cur.markers_m[i].z() < cur.markers_m[contact].z()) contact = static_cast<int>(i);
  }
  if (contact < 0) return std::nullopt;
  const Eigen::Vector3d v_contact = (cur.markers_m[contact] - prev.markers_m[contact]) / dt_s;
  FootMotion m;
  m.cart_speed_mps = -v_contact.x();
  for (size_t i = 0; i < cur.markers_m.size() && i < prev.markers_m.size(); ++i) {
    if (!cur.markers_m[i].allFinite() || !prev.markers_m[i].allFinite()) continue;
    const Eigen::Vector3d v = (cur.markers_m[i] - prev.markers_m[i]) / dt_s;
    m.spread_mps = std::max(m.spread_mps, (v - v_contact).norm());
  }
  return m;
}

void FootReferenced::trackContacts(const Support& s, int64_t time_us, bool first, FootStep* step) {
  for (Foot foot : {Foot::kLeft, Foot::kRight}) {
    const int i = foot == Foot::kLeft ? 0 : 1;
    if (!s.seen(foot)) continue;  // an occluded foot keeps its state
    const bool grounded = s.grounded(foot);
    if (grounded && !was_grounded_[i]) {
      // A foot already on the floor when the recording starts is taken as settled.
      contact_us_[i] = first ? time_us - static_cast<int64_t>(std::llround(cfg_.settle_s * 1e6)) : time_us;
      if (!first && step) step->touch_down = foot;
    } else if (!grounded && was_grounded_[i] && !first) {
      stance_s_[i] = static_cast<double>(time_us - contact_us_[i]) * 1e-6;
      if (step) step->lift_off = foot;
    }
    was_grounded_[i] = grounded;
  }
}

bool FootReferenced::landedFromFlight(Foot foot) const {
  const int i = foot == Foot::kLeft ? 0 : 1, o = 1 - i;
  if (was_grounded_[o] || !std::isfinite(stance_s_[o])) return false;  // the other foot stands, or never lifted
  const int64_t other_lift_off_us = contact_us_[o] + static_cast<int64_t>(std::llround(stance_s_[o] * 1e6));
  return other_lift_off_us <= contact_us_[i];
}

bool FootReferenced::settledFlat(Foot foot, const Support& s, const FootMotion& m, int64_t time_us) const {
  const double max_spread_mps =
      std::max(cfg_.roll_max_spread_mps, cfg_.roll_max_spread_speed_fraction * std::abs(m.cart_speed_mps));
  if (!s.grounded(foot) || !(m.spread_mps <= max_spread_mps)) return false;
  const int i = foot == Foot::kLeft ? 0 : 1;
  double settle_s = cfg_.settle_s;
  const double fraction = landedFromFlight(foot) ? cfg_.flight_settle_stance_fraction : cfg_.settle_stance_fraction;
  if (std::isfinite(stance_s_[i])) settle_s = std::min(settle_s, fraction * stance_s_[i]);
  return static_cast<double>(time_us - contact_us_[i]) * 1e-6 >= settle_s;
}

double FootReferenced::plantedSd(Foot foot, const Support& s, const FootMotion& m, int64_t time_us) const {
  if (!settledFlat(foot, s, m, time_us)) return kNaN;
  const int i = foot == Foot::kLeft ? 0 : 1;
  const double z = foot == Foot::kLeft ? s.left_z_m : s.right_z_m;
  if (std::isfinite(floor_z_[i]) && z > floor_z_[i] + cfg_.lift_margin_m) return kNaN;  // lifting off
  const double base = cfg_.kalman.speed_meas_noise_mps, roll = cfg_.roll_sd_gain * m.spread_mps;
  return std::sqrt(base * base + roll * roll);
}

void FootReferenced::trackFloors(const FeetObservation& cur, const Support& s, double dt_s) {
  constexpr double kFloorTimeConstantS = 1.0;  // averages the cart's vibration out of the planted height
  for (Foot foot : {Foot::kLeft, Foot::kRight}) {
    const std::optional<FootMotion> m = footMotion(prev_->of(foot), cur.of(foot), dt_s);
    if (!m || !settledFlat(foot, s, *m, cur.time_us)) continue;
    const int i = foot == Foot::kLeft ? 0 : 1;
    const double z = foot == Foot::kLeft ? s.left_z_m : s.right_z_m;
    if (!std::isfinite(floor_z_[i]))
      floor_z_[i] = z;
    else if (z <= floor_z_[i] + cfg_.lift_margin_m)
      floor_z_[i] += std::min(1.0, dt_s / kFloorTimeConstantS) * (z - floor_z_[i]);
  }
}

FootStep FootReferenced::update(const MocapFrame& f) {
  FootStep step;
  ++counters_.frames;
  const FeetObservation cur{f.time_us, observe(f, left_labels_), observe(f, right_labels_)};
  if (!prev_) {
    time_us_ = first_time_us_ = f.time_us;
    trackContacts(support(cur), f.time_us, true, nullptr);
    record(0.0, kf_.state(), kf_.covariance());
    advance(cur);
    return step;
  }
  const double dt_s = static_cast<double>(f.time_us - prev_->time_us) * 1e-6;
  if (!(dt_s > 0.0)) return step;  // the caller delivers frames in time order; equal times carry nothing new
  time_us_ = f.time_us;
  if (dt_s > cfg_.max_frame_gap_s) {
    ++counters_.frame_gaps;
    kf_.predict(dt_s);
    record(dt_s, kf_.state(), kf_.covariance());
    trackContacts(support(cur), f.time_us, false, &step);
    advance(cur);
    return step;
  }
  const Support s = support(cur);
  trackContacts(s, f.time_us, false, &step);
  chooseStance(s, f.time_us);
  step.stance = stance_;
  const CartSpeedMeasurements m = measureCartSpeed(cur, s, dt_s);
  trackFloors(cur, s, dt_s);
  leapFrogStep(m, dt_s, step);
  step.planted = m.from_stance_mps.has_value() && std::isfinite(m.stance_sd_mps);
  if (step.planted) step.meas_sd_mps = m.stance_sd_mps;
  filterStep(m, dt_s);
  advance(cur);
  return step;
}

FootReferenced::Support FootReferenced::support(const FeetObservation& feet) const {
  Support s;
  s.left_z_m = feet.left.lowest_z_m;
  s.right_z_m = feet.right.lowest_z_m;
  s.left_grounded = std::isfinite(s.left_z_m) && s.left_z_m < cfg_.stance_max_height_m;
  s.right_grounded = std::isfinite(s.right_z_m) && s.right_z_m < cfg_.stance_max_height_m;
  return s;
}

void FootReferenced::chooseStance(const Support& s, int64_t time_us) {
  // The lower grounded foot, with hysteresis. An occluded stance foot keeps its role for occlusion_hold_s: the other
  // foot being the only one seen does not make it the stance foot.
  const bool stance_visible = s.seen(stance_);
  if (stance_visible) stance_seen_us_ = time_us;
  const bool hold = stance_ != Foot::kNone && !stance_visible &&
                    static_cast<double>(time_us - stance_seen_us_) * 1e-6 < cfg_.occlusion_hold_s;
  if (hold) return;
  if (s.left_grounded && s.right_grounded) {
    if (stance_ == Foot::kNone)
      stance_ = s.left_z_m <= s.right_z_m ? Foot::kLeft : Foot::kRight;
    else if (stance_ == Foot::kLeft && s.right_z_m < s.left_z_m - cfg_.switch_margin_m)
      stance_ = Foot::kRight;
    else if (stance_ == Foot::kRight && s.left_z_m < s.right_z_m - cfg_.switch_margin_m)
      stance_ = Foot::kLeft;
  } else if (s.left_grounded) {
    stance_ = Foot::kLeft;
  } else if (s.right_grounded) {
    stance_ = Foot::kRight;
  }  // neither visible near the floor: keep the last stance foot
  if (stance_ != Foot::kNone && !stance_visible) stance_seen_us_ = time_us;
}

FootReferenced::CartSpeedMeasurements FootReferenced::measureCartSpeed(const FeetObservation& cur, const Support& s,
                                                                       double dt_s) const {
  // Eq. 1: the cart's speed is minus the stance foot's forward speed in the cart frame.
  CartSpeedMeasurements m;
  const Foot other = otherFoot(stance_);
  const std::optional<FootMotion> stance_motion = footMotion(prev_->of(stance_), cur.of(stance_), dt_s);
  const std::optional<FootMotion> other_motion = footMotion(prev_->of(other), cur.of(other), dt_s);
  // Only a grounded foot is still in the world: a stance foot seen above the floor has lifted into swing.
  if (stance_motion && s.grounded(stance_)) {
    m.from_stance_mps = stance_motion->cart_speed_mps;
    m.stance_sd_mps = plantedSd(stance_, s, *stance_motion, cur.time_us);
  }
  if (other_motion) {
    m.from_other_mps = other_motion->cart_speed_mps;
    m.other_sd_mps = plantedSd(other, s, *other_motion, cur.time_us);
  }
  m.other_grounded = s.grounded(other);
  m.double_support =
      s.left_grounded && s.right_grounded && std::abs(s.left_z_m - s.right_z_m) < cfg_.double_support_dz_m;
  return m;
}

void FootReferenced::leapFrogStep(const CartSpeedMeasurements& m, double dt_s, FootStep& step) {
  // Nothing is added without a stance-foot displacement.
  if (!m.from_stance_mps) {
    ++counters_.frames_without_stance;
    return;
  }
  raw_speed_mps_ = *m.from_stance_mps;
  raw_distance_m_ += raw_speed_mps_ * dt_s;
  step.measured = true;
  step.raw_speed_mps = raw_speed_mps_;
}

void FootReferenced::record(double dt_s, const Eigen::Vector2d& x_prior, const Eigen::Matrix2d& P_prior) {
  if (history_max_ == 0) return;
  if (history_.size() >= history_max_) {
    ++counters_.history_overflow;
    return;
  }
  history_.push_back(HistoryStep{time_us_, dt_s, x_prior, kf_.state(), P_prior, kf_.covariance()});
}

void FootReferenced::tryStartFilter(const CartSpeedMeasurements& m) {
  // No standstill is assumed: the filter starts on the first run of planted stance-foot measurements that agree
  // (a standstill gives such a run at once). Until then its distance is the raw leap-frog's.
  if (!m.from_stance_mps || !std::isfinite(m.stance_sd_mps) || stance_ != init_foot_) {
    init_speeds_.clear();  // successive measurements of one planted foot
    init_foot_ = stance_;
    if (!m.from_stance_mps || !std::isfinite(m.stance_sd_mps)) return;
  }
  init_speeds_.push_back(*m.from_stance_mps);
  const size_t n = static_cast<size_t>(std::max(1, cfg_.init_measurements));
  if (init_speeds_.size() > n) init_speeds_.erase(init_speeds_.begin());
  if (init_speeds_.size() < n) return;
  double mean = 0.0, var = 0.0;
  for (double v : init_speeds_) mean += v;
  mean /= static_cast<double>(n);
  for (double v : init_speeds_) var += (v - mean) * (v - mean);
  var /= static_cast<double>(n > 1 ? n - 1 : 1);
  if (std::sqrt(var) > cfg_.init_spread_mps) return;
  const double speed_sd = std::max(cfg_.kalman.initial_speed_sd_mps, std::sqrt(var / static_cast<double>(n)));
  // The best guess of the distance before the start: the cart moved at that speed since the first frame (0 after a
  // standstill). The raw distance is no better: it followed whichever foot was lowest, swing or not.
  const double since_first_s = static_cast<double>(time_us_ - first_time_us_) * 1e-6;
  kf_.reset(mean * since_first_s, mean, speed_sd * since_first_s, speed_sd);
  filter_started_ = true;
  init_speeds_.clear();
}

void FootReferenced::filterStep(const CartSpeedMeasurements& m, double dt_s) {
  kf_.predict(dt_s);
  const Eigen::Vector2d x_prior = kf_.state();
  const Eigen::Matrix2d P_prior = kf_.covariance();
  if (!filter_started_) {
    tryStartFilter(m);
    // Not started: the speed is unknown (the smoother extrapolates back from the start), the distance the raw one.
    constexpr double kUnknownSpeedSdMps = 10.0;
    if (!filter_started_) kf_.reset(raw_distance_m_, 0.0, 0.0, kUnknownSpeedSdMps);
    record(dt_s, x_prior, P_prior);
    return;
  }
  if (m.from_stance_mps && !std::isfinite(m.stance_sd_mps)) ++counters_.not_planted;
  const bool accepted = updateFilterWithFeet(m);
  trackRejections(m, accepted);
  if (accepted) ++accepted_total_;
  record(dt_s, x_prior, P_prior);
}

bool FootReferenced::updateFilterWithFeet(const CartSpeedMeasurements& m) {
  // The planted stance foot; in double support also the other foot if planted (the trailing foot is settled while
  // the leading one is still landing). A stance-foot measurement the gate rejects while the other planted foot
  // agrees with the filter means the stance decision was wrong (the feet were confused during an occlusion): use
  // the other foot and switch. A foot that is not planted (swing, flight, early stance) measures nothing: the
  // filter holds the speed.
  const double from_stance_mps = m.from_stance_mps.value_or(kNaN);
  const double from_other_mps = m.from_other_mps.value_or(kNaN);
  const bool have_stance = std::isfinite(from_stance_mps) && std::isfinite(m.stance_sd_mps);
  const bool have_other = std::isfinite(from_other_mps) && std::isfinite(m.other_sd_mps);
  const bool stance_accepted = have_stance && kf_.updateSpeed(from_stance_mps, m.stance_sd_mps);
  const bool stance_rejected = have_stance && !stance_accepted;
  // Overruling the height-based stance decision needs a filter that has earned trust (it has followed the feet for a
  // while); a filter that starts wrong re-acquires instead.
  const bool trusted = accepted_total_ >= cfg_.trust_after_accepted;
  const bool may_overrule = stance_rejected && m.other_grounded && trusted;
  if (!have_other || !(m.double_support || may_overrule)) return stance_accepted;
  const bool other_accepted = kf_.updateSpeed(from_other_mps, m.other_sd_mps);
  if (other_accepted && stance_rejected && !m.double_support) {
    stance_ = otherFoot(stance_);
    ++counters_.stance_corrected;
  }
  return stance_accepted || other_accepted;
}

void FootReferenced::trackRejections(const CartSpeedMeasurements& m, bool accepted) {
  const bool have_stance = m.from_stance_mps && std::isfinite(m.stance_sd_mps);
  const bool have_other = m.from_other_mps && std::isfinite(m.other_sd_mps) && m.other_grounded;
  const bool had_measurement = have_stance || have_other;
  if (accepted) {
    consecutive_rejects_ = 0;
    return;
  }
  if (!had_measurement) return;
  ++counters_.gated;
  if (++consecutive_rejects_ >= cfg_.max_consecutive_rejects) {
    // A long run in which no foot agrees with the filter: the filter, not the feet, is wrong. Re-acquire on the
    // geometric evidence, the stance foot chosen by height.
    kf_.resetSpeed(have_stance ? *m.from_stance_mps : *m.from_other_mps, cfg_.kalman.speed_meas_noise_mps);
    ++counters_.reacquired;
    consecutive_rejects_ = 0;
  }
}

std::vector<FootSmoothedStep> FootReferenced::smoothed() const {
  std::vector<FootSmoothedStep> out;
  if (history_.empty() || counters_.history_overflow > 0) return out;
  RtsSmoother<2> rts;
  for (const HistoryStep& h : history_) {
    rts.push(h.time_us, SpeedKalman::transition(h.dt_s), h.x_prior, h.P_prior, h.x_post, h.P_post);
  }
  for (const auto& sm : rts.smooth()) {
    out.push_back({sm.time_us, sm.x(SpeedKalman::kDistance), sm.x(SpeedKalman::kSpeed),
                   sm.P(SpeedKalman::kDistance, SpeedKalman::kDistance)});
  }
  return out;
}

void FootReferenced::advance(const FeetObservation& cur) {
  prev_ = cur;
  time_us_ = cur.time_us;
}

CartPose FootReferenced::filteredPose() const {
  CartPose p;
  p.time_us = time_us_;
  p.method = Method::kFoot;
  p.x_m = kf_.distance();
  p.forward_speed_mps = kf_.speed();
  p.distance_m = kf_.distance();
  // The method measures only the distance along a straight path: y and yaw stay 0, and so do their variances.
  p.covariance[kCovXX] = kf_.covariance()(SpeedKalman::kDistance, SpeedKalman::kDistance);
  p.covariance[kCovYY] = 0.0;
  p.covariance[kCovYawYaw] = 0.0;
  p.valid = prev_.has_value();
  return p;
}

CartPose FootReferenced::rawPose() const {
  CartPose p;
  p.time_us = time_us_;
  p.method = Method::kFootRaw;
  p.x_m = raw_distance_m_;
  p.forward_speed_mps = raw_speed_mps_;
  p.distance_m = raw_distance_m_;
  p.valid = prev_.has_value();
  return p;
}

namespace {
void saveObservation(StateWriter& w, const std::vector<Eigen::Vector3d>& markers, double lowest_z_m) {
  w.f64(lowest_z_m);
  w.i64(static_cast<int64_t>(markers.size()));
  for (const Eigen::Vector3d& m : markers) w.mat(Eigen::Matrix<double, 3, 1>(m));
}
bool restoreObservation(StateReader& r, std::vector<Eigen::Vector3d>& markers, double& lowest_z_m) {
  lowest_z_m = r.f64();
  markers.resize(r.count(24));
  for (Eigen::Vector3d& m : markers) {
    Eigen::Matrix<double, 3, 1> v;
    r.mat(v);
    m = v;
  }
  return r.ok();
}
}  // namespace

void FootReferenced::save(StateWriter& w) const {
  w.mat(Eigen::Matrix<double, 2, 1>(kf_.state()));
  w.mat(Eigen::Matrix<double, 2, 2>(kf_.covariance()));
  w.boolean(prev_.has_value());
  if (prev_) {
    w.i64(prev_->time_us);
    saveObservation(w, prev_->left.markers_m, prev_->left.lowest_z_m);
    saveObservation(w, prev_->right.markers_m, prev_->right.lowest_z_m);
  }
  w.u8(static_cast<uint8_t>(stance_));
  w.f64(raw_distance_m_), w.f64(raw_speed_mps_);
  w.i64(time_us_), w.i64(first_time_us_), w.i64(consecutive_rejects_), w.i64(accepted_total_), w.i64(stance_seen_us_);
  for (int i = 0; i < 2; ++i) {
    w.i64(contact_us_[i]), w.boolean(was_grounded_[i]), w.f64(stance_s_[i]), w.f64(floor_z_[i]);
  }
  w.boolean(filter_started_);
  w.i64(static_cast<int64_t>(init_speeds_.size()));
  for (double v : init_speeds_) w.f64(v);
  w.u8(static_cast<uint8_t>(init_foot_));
  const FootCounters& c = counters_;
  for (int64_t v : {c.frames, c.frames_without_stance, c.gated, c.reacquired, c.stance_corrected, c.frame_gaps,
                    c.not_planted, c.history_overflow})
    w.i64(v);
}

bool FootReferenced::restore(StateReader& r) {
  Eigen::Matrix<double, 2, 1> x;
  Eigen::Matrix<double, 2, 2> P;
  r.mat(x), r.mat(P);
  kf_.setState(x, P);
  prev_.reset();
  if (r.boolean()) {
    FeetObservation o;
    o.time_us = r.i64();
    restoreObservation(r, o.left.markers_m, o.left.lowest_z_m);
    restoreObservation(r, o.right.markers_m, o.right.lowest_z_m);
    prev_ = std::move(o);
  }
  const auto foot = [&r] {
    const uint8_t v = r.u8();
    return v <= 2 ? static_cast<Foot>(v) : Foot::kNone;
  };
  stance_ = foot();
  raw_distance_m_ = r.f64(), raw_speed_mps_ = r.f64();
  time_us_ = r.i64(), first_time_us_ = r.i64();
  consecutive_rejects_ = r.i32in64();
  accepted_total_ = r.i64(), stance_seen_us_ = r.i64();
  for (int i = 0; i < 2; ++i) {
    contact_us_[i] = r.i64(), was_grounded_[i] = r.boolean(), stance_s_[i] = r.f64(), floor_z_[i] = r.f64();
  }
  filter_started_ = r.boolean();
  init_speeds_.resize(r.count(8));
  for (double& v : init_speeds_) v = r.f64();
  init_foot_ = foot();
  FootCounters& c = counters_;
  for (int64_t* v : {&c.frames, &c.frames_without_stance, &c.gated, &c.reacquired, &c.stance_corrected, &c.frame_gaps,
                     &c.not_planted, &c.history_overflow})
    *v = r.i64();
  history_.clear();  // the smoother's history is offline only: it starts again after a resume
  return r.ok();
}

}  // namespace mocart
