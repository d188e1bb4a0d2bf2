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
  // Eq. 1: the cart's speed is minus the stance-foot markers' forward speed in the cart frame.
  double sum = 0.0;
  int n = 0;
  for (size_t i = 0; i < cur.p.size() && i < prev.p.size(); ++i) {
    if (cur.p[i].allFinite() && prev.p[i].allFinite()) {
      sum += (cur.p[i].x() - prev.p[i].x()) / dt;
      ++n;
    }
  }
  if (n == 0) return std::nullopt;
  return sum / n;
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

  // Stance foot: the lower one, with hysteresis, and only if it is near the floor.
  const double hl = cur.left.height_m, hr = cur.right.height_m;
  const bool l_ok = std::isfinite(hl) && hl < cfg_.stance_max_height_m;
  const bool r_ok = std::isfinite(hr) && hr < cfg_.stance_max_height_m;
  if (l_ok && r_ok) {
    if (stance_ == Foot::kNone) stance_ = hl <= hr ? Foot::kLeft : Foot::kRight;
    else if (stance_ == Foot::kLeft && hr < hl - cfg_.switch_margin_m) stance_ = Foot::kRight;
    else if (stance_ == Foot::kRight && hl < hr - cfg_.switch_margin_m) stance_ = Foot::kLeft;
  } else if (l_ok) {
    stance_ = Foot::kLeft;
  } else if (r_ok) {
    stance_ = Foot::kRight;
  }  // neither visible near the floor: keep the last stance foot (it may be occluded)
  step.stance = stance_;

  const auto vl = meanForwardVelocity(prev_->left, cur.left, dt);
  const auto vr = meanForwardVelocity(prev_->right, cur.right, dt);
  const std::optional<double> v_stance = stance_ == Foot::kLeft ? vl : stance_ == Foot::kRight ? vr : std::nullopt;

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
  kf_.predict(dt);
  std::vector<double> meas;
  if (v_stance) meas.push_back(-*v_stance);
  const bool double_support = l_ok && r_ok && std::abs(hl - hr) < cfg_.double_support_dz_m;
  if (double_support) {
    const auto& other = stance_ == Foot::kLeft ? vr : vl;
    if (other) meas.push_back(-*other);
  }
  for (double z : meas) {
    if (kf_.updateSpeed(z)) {
      consecutive_rejects_ = 0;
    } else {
      ++counters_.gated;
      if (++consecutive_rejects_ >= cfg_.max_consecutive_rejects) {
        // A long run of rejections means the filter, not the feet, is wrong: re-acquire with a wide noise.
        kf_.updateSpeed(z, 1e3);
        ++counters_.reacquired;
        consecutive_rejects_ = 0;
      }
    }
  }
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
