#include "mocart/core/foot_reference.hpp"
#include "mocart/core/registry.hpp"

#include <cmath>

namespace mocart {

namespace {

Foot otherFoot(Foot stance) { return stance == Foot::kLeft ? Foot::kRight : Foot::kLeft; }

/// CartPose::covariance is (x, y, yaw) row-major: the slot of a diagonal element.
enum PoseCovarianceSlot : int { kCovXX = 0, kCovYY = 4, kCovYawYaw = 8 };

}  // namespace

FootReferenced::FootReferenced(FootConfig c) : cfg_(std::move(c)), kf_(cfg_.kalman) {}

FootReferenced::FootObservation FootReferenced::observe(const MocapFrame& f,
                                                        const std::vector<std::string>& labels) const {
  FootObservation o;
  o.markers_m.assign(labels.size(), Eigen::Vector3d::Constant(kNaN));
  for (const Marker& m : f.markers) {
    if (!m.visible || !m.p_m.allFinite()) continue;
    for (size_t i = 0; i < labels.size(); ++i) {
      if (m.label == labels[i]) {
        o.markers_m[i] = m.p_m;
        if (!(m.p_m.z() >= o.lowest_z_m)) o.lowest_z_m = m.p_m.z();  // NaN-safe min
      }
    }
  }
  return o;
}

std::optional<double> FootReferenced::contactMarkerVelocity(const FootObservation& prev, const FootObservation& cur,
                                                            double dt_s) {
  // A real foot rolls (heel strike to foot flat to toe-off): the marker nearest the floor is the one at the contact,
  // still in the world.
  int contact = -1;
  for (size_t i = 0; i < cur.markers_m.size() && i < prev.markers_m.size(); ++i) {
    if (cur.markers_m[i].allFinite() && prev.markers_m[i].allFinite() &&
        (contact < 0 || cur.markers_m[i].z() < cur.markers_m[contact].z())) {
      contact = static_cast<int>(i);
    }
  }
  if (contact < 0) return std::nullopt;
  return (cur.markers_m[contact].x() - prev.markers_m[contact].x()) / dt_s;
}

FootStep FootReferenced::update(const MocapFrame& f) {
  FootStep step;
  ++counters_.frames;
  const FeetObservation cur{f.time_us, observe(f, cfg_.left_markers), observe(f, cfg_.right_markers)};
  if (!prev_) {
    advance(cur);
    return step;
  }
  const double dt_s = static_cast<double>(f.time_us - prev_->time_us) * 1e-6;
  if (!(dt_s > 0.0)) return step;  // the caller delivers frames in time order; equal times carry nothing new
  if (dt_s > cfg_.max_frame_gap_s) {
    ++counters_.frame_gaps;
    kf_.predict(dt_s);
    advance(cur);
    return step;
  }
  const Support s = support(cur);
  chooseStance(s, f.time_us);
  step.stance = stance_;
  const CartSpeedMeasurements m = measureCartSpeed(cur, s, dt_s);
  leapFrogStep(m, dt_s, step);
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
  auto cartSpeedFrom = [&](Foot foot) -> std::optional<double> {
    const std::optional<double> v = contactMarkerVelocity(prev_->of(foot), cur.of(foot), dt_s);
    if (!v) return std::nullopt;
    return -*v;
  };
  CartSpeedMeasurements m;
  // Only a grounded foot is still in the world: a stance foot seen above the floor has lifted into swing.
  if (s.grounded(stance_)) m.from_stance_mps = cartSpeedFrom(stance_);
  const Foot other = otherFoot(stance_);
  m.from_other_mps = cartSpeedFrom(other);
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

void FootReferenced::filterStep(const CartSpeedMeasurements& m, double dt_s) {
  kf_.predict(dt_s);
  const bool accepted = updateFilterWithFeet(m);
  trackRejections(m, accepted);
  if (accepted) ++accepted_total_;
}

bool FootReferenced::updateFilterWithFeet(const CartSpeedMeasurements& m) {
  // The stance foot always; in double support both feet. A stance-foot measurement the gate rejects while the other
  // grounded foot agrees with the filter means the stance decision was wrong (the feet were confused during an
  // occlusion): use the other foot and switch.
  const double from_stance_mps = m.from_stance_mps.value_or(kNaN);
  const double from_other_mps = m.from_other_mps.value_or(kNaN);
  const bool have_stance = std::isfinite(from_stance_mps), have_other = std::isfinite(from_other_mps);
  const bool stance_accepted = have_stance && kf_.updateSpeed(from_stance_mps);
  const bool stance_rejected = have_stance && !stance_accepted;
  // Overruling the height-based stance decision needs a filter that has earned trust (it has followed the feet for a
  // while); a filter that starts wrong (e.g. a recording that begins mid-stride) re-acquires instead.
  const bool trusted = accepted_total_ >= cfg_.trust_after_accepted;
  const bool may_overrule = stance_rejected && m.other_grounded && trusted;
  if (!have_other || !(m.double_support || may_overrule)) return stance_accepted;
  const bool other_accepted = kf_.updateSpeed(from_other_mps);
  if (other_accepted && stance_rejected && !m.double_support) {
    stance_ = otherFoot(stance_);
    ++counters_.stance_corrected;
  }
  return stance_accepted || other_accepted;
}

void FootReferenced::trackRejections(const CartSpeedMeasurements& m, bool accepted) {
  const double from_stance_mps = m.from_stance_mps.value_or(kNaN);
  const double from_other_mps = m.from_other_mps.value_or(kNaN);
  const bool have_stance = std::isfinite(from_stance_mps);
  const bool had_measurement = have_stance || (std::isfinite(from_other_mps) && m.other_grounded);
  if (accepted) {
    consecutive_rejects_ = 0;
    return;
  }
  if (!had_measurement) return;
  ++counters_.gated;
  if (++consecutive_rejects_ >= cfg_.max_consecutive_rejects) {
    // A long run in which no foot agrees with the filter: the filter, not the feet, is wrong. Re-acquire on the
    // geometric evidence, the stance foot chosen by height.
    kf_.resetSpeed(have_stance ? from_stance_mps : from_other_mps, cfg_.kalman.speed_meas_noise_mps);
    ++counters_.reacquired;
    consecutive_rejects_ = 0;
  }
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

}  // namespace mocart
