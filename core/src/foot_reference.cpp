#include "mocart/core/foot_reference.hpp"

#include <cmath>

namespace mocart {

FootReferenced::FootReferenced(FootConfig c) : cfg_(std::move(c)), kf_(cfg_.kalman) {}

FootReferenced::FootObs FootReferenced::observe(const MocapFrame& f, const std::vector<std::string>& labels) const {
  FootObs o;
  o.p.assign(labels.size(), Eigen::Vector3d::Constant(kNaN));
  for (const Marker& m : f.markers) {
    if (!m.visible || !m.p_m.allFinite()) continue;
    for (size_t i = 0; i < labels.size(); ++i) {
      if (m.label == labels[i]) {
        o.p[i] = m.p_m;
        if (!(m.p_m.z() >= o.height_m)) o.height_m = m.p_m.z();  // NaN-safe min
      }
    }
  }
  return o;
}

std::optional<double> FootReferenced::meanForwardVelocity(const FootObs& prev, const FootObs& cur, double dt) {
  // Eq. 1: the cart's speed is minus the stance foot's forward speed in the cart frame. A real foot rolls (heel
  // strike to foot flat to toe-off): the marker nearest the floor is the one at the contact, still in the world.
  int best = -1;
  for (size_t i = 0; i < cur.p.size() && i < prev.p.size(); ++i) {
    if (cur.p[i].allFinite() && prev.p[i].allFinite() && (best < 0 || cur.p[i].z() < cur.p[best].z())) {
      best = static_cast<int>(i);
    }
  }
  if (best < 0) return std::nullopt;
  return (cur.p[best].x() - prev.p[best].x()) / dt;
}

FootStep FootReferenced::update(const MocapFrame& f) {
  FootStep step;
  ++counters_.frames;
  Prev cur{f.time_us, observe(f, cfg_.left_markers), observe(f, cfg_.right_markers)};
  if (!prev_) {
    prev_ = cur;
    time_us_ = f.time_us;
    return step;
  }
  const double dt = static_cast<double>(f.time_us - prev_->time_us) * 1e-6;
  if (!(dt > 0.0)) return step;  // the caller delivers frames in time order; equal times carry nothing new
  if (dt > cfg_.max_frame_gap_s) {
    ++counters_.frame_gaps;
    kf_.predict(dt);
    prev_ = cur;
    time_us_ = f.time_us;
    return step;
  }

  // Stance foot: the lower one, with hysteresis, and only if it is near the floor. An occluded stance foot keeps
  // its role for occlusion_hold_s: the other foot being the only one seen does not make it the stance foot.
  const double hl = cur.left.height_m, hr = cur.right.height_m;
  const bool l_ok = std::isfinite(hl) && hl < cfg_.stance_max_height_m;
  const bool r_ok = std::isfinite(hr) && hr < cfg_.stance_max_height_m;
  const bool stance_visible =
      (stance_ == Foot::kLeft && std::isfinite(hl)) || (stance_ == Foot::kRight && std::isfinite(hr));
  if (stance_visible) stance_seen_us_ = f.time_us;
  const bool hold = stance_ != Foot::kNone && !stance_visible &&
                    static_cast<double>(f.time_us - stance_seen_us_) * 1e-6 < cfg_.occlusion_hold_s;
  if (hold) {
    // keep the occluded stance foot
  } else if (l_ok && r_ok) {
    if (stance_ == Foot::kNone)
      stance_ = hl <= hr ? Foot::kLeft : Foot::kRight;
    else if (stance_ == Foot::kLeft && hr < hl - cfg_.switch_margin_m)
      stance_ = Foot::kRight;
    else if (stance_ == Foot::kRight && hl < hr - cfg_.switch_margin_m)
      stance_ = Foot::kLeft;
  } else if (l_ok) {
    stance_ = Foot::kLeft;
  } else if (r_ok) {
    stance_ = Foot::kRight;
  }  // neither visible near the floor: keep the last stance foot
  if (stance_ != Foot::kNone && !stance_visible && !hold) stance_seen_us_ = f.time_us;
  step.stance = stance_;

  const auto vl = meanForwardVelocity(prev_->left, cur.left, dt);
  const auto vr = meanForwardVelocity(prev_->right, cur.right, dt);
  // Only a grounded foot is still in the world: a stance foot seen above the floor has lifted into swing.
  const bool stance_grounded = stance_ == Foot::kLeft ? l_ok : stance_ == Foot::kRight ? r_ok : false;
  const std::optional<double> v_stance = !stance_grounded ? std::nullopt : stance_ == Foot::kLeft ? vl : vr;

  // Raw method, Eq. 2: distance is the sum of stance-foot displacements (nothing is added without one).
  if (v_stance) {
    raw_speed_mps_ = -*v_stance;
    raw_distance_m_ += raw_speed_mps_ * dt;
    step.measured = true;
    step.raw_speed_mps = raw_speed_mps_;
  } else {
    ++counters_.frames_without_stance;
  }

  // Kalman filter: predict through gaps; update with the stance foot, and in double support with both feet.
  // A stance-foot measurement the gate rejects while the other grounded foot agrees with the filter means the
  // stance decision was wrong (the feet were confused during an occlusion): use the other foot and switch.
  kf_.predict(dt);
  const auto& v_other_opt = stance_ == Foot::kLeft ? vr : vl;
  const double zs = v_stance ? -*v_stance : kNaN;        // cart speed from the stance foot
  const double zo = v_other_opt ? -*v_other_opt : kNaN;  // and from the other foot
  const bool other_grounded = stance_ == Foot::kLeft ? r_ok : l_ok;
  const bool double_support = l_ok && r_ok && std::abs(hl - hr) < cfg_.double_support_dz_m;
  const bool have_s = std::isfinite(zs), have_o = std::isfinite(zo);
  bool accepted = have_s && kf_.updateSpeed(zs);
  // Overruling the height-based stance decision needs a filter that has earned trust (it has followed the feet
  // for a while); a filter that starts wrong (e.g. a recording that begins mid-stride) re-acquires instead.
  const bool trusted = accepted_total_ >= cfg_.trust_after_accepted;
  if (have_o && (double_support || (have_s && !accepted && other_grounded && trusted))) {
    const bool ok = kf_.updateSpeed(zo);
    if (ok && have_s && !accepted && !double_support) {
      stance_ = stance_ == Foot::kLeft ? Foot::kRight : Foot::kLeft;
      ++counters_.stance_corrected;
    }
    accepted = accepted || ok;
  }
  const bool had_measurement = have_s || (have_o && other_grounded);
  if (had_measurement && !accepted) {
    ++counters_.gated;
    if (++consecutive_rejects_ >= cfg_.max_consecutive_rejects) {
      // A long run in which no foot agrees with the filter: the filter, not the feet, is wrong. Re-acquire on the
      // geometric evidence, the stance foot chosen by height.
      kf_.resetSpeed(have_s ? zs : zo, cfg_.kalman.speed_meas_noise_mps);
      ++counters_.reacquired;
      consecutive_rejects_ = 0;
    }
  } else if (accepted) {
    consecutive_rejects_ = 0;
  }
  if (accepted) ++accepted_total_;
  prev_ = cur;
  time_us_ = f.time_us;
  return step;
}

CartPose FootReferenced::filteredPose() const {
  CartPose p;
  p.time_us = time_us_;
  p.method = Method::kFoot;
  p.x_m = kf_.distance();
  p.forward_speed_mps = kf_.speed();
  p.distance_m = kf_.distance();
  p.covariance[0] = kf_.covariance()(0, 0);
  p.covariance[4] = 0.0;
  p.covariance[8] = 0.0;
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
