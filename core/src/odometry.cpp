#include "mocart/core/odometry.hpp"
#include "mocart/core/registry.hpp"

#include "mocart/core/geometry.hpp"
#include "mocart/core/safe_math.hpp"

#include <cmath>

namespace mocart {

WheelTravel wheelTravel(int64_t d_left_counts, int64_t d_right_counts, const WheelGeometry& g) {
  // Eq. 3: d = pi * D * n / C for each wheel.
  return {kPi * g.left_diameter_m * static_cast<double>(d_left_counts) / g.counts_per_rev,
          kPi * g.right_diameter_m * static_cast<double>(d_right_counts) / g.counts_per_rev};
}

BodyIncrement bodyIncrement(const WheelTravel& w, double separation_m) {
  return {0.5 * (w.right_m + w.left_m), (w.right_m - w.left_m) / separation_m};
}

Planar deadReckonStep(const Planar& p, double ds_m, double dyaw_rad) {
  // Eq. 4, with the heading at the middle of the step (second-order accurate on arcs).
  const double mid = p.yaw_rad + 0.5 * dyaw_rad;
  return {p.x_m + ds_m * std::cos(mid), p.y_m + ds_m * std::sin(mid), p.yaw_rad + dyaw_rad};
}

CartPose WheelOdometry::update(const EncoderSample& s) {
  if (!prev_) {
    prev_ = s;
    CartPose out;
    out.time_us = s.time_us;
    out.method = Method::kOdom;
    out.valid = true;
    return out;
  }
  const int64_t dl = satSub(s.left_count, prev_->left_count);
  const int64_t dr = satSub(s.right_count, prev_->right_count);
  const double dt = usToSeconds(satSub(s.time_us, prev_->time_us));
  const BodyIncrement inc = bodyIncrement(wheelTravel(dl, dr, geom_), geom_.separation_m);
  pose_ = deadReckonStep(pose_, inc.ds_m, inc.dyaw_rad);
  distance_m_ += inc.ds_m;
  prev_ = s;

  CartPose out;
  out.time_us = s.time_us;
  out.method = Method::kOdom;
  out.x_m = pose_.x_m;
  out.y_m = pose_.y_m;
  out.yaw_rad = pose_.yaw_rad;
  out.forward_speed_mps = dt > 0 ? inc.ds_m / dt : 0.0;
  out.yaw_rate_radps = dt > 0 ? inc.dyaw_rad / dt : 0.0;
  out.distance_m = distance_m_;
  out.valid = true;
  return out;
}

bool GyroOdometry::addGyro(const GyroSample& s) {
  if (!s.valid || !std::isfinite(s.yaw_rate_radps) || !(s.dt_s > 0.0) || s.dt_s > 1.0) return false;
  // Prefer the device's own delta angle (no sampling error); fall back to rate * dt.
  const double angle = std::isfinite(s.delta_angle_rad) ? s.delta_angle_rad : s.yaw_rate_radps * s.dt_s;
  have_gyro_ = true;
  last_rate_radps_ = s.yaw_rate_radps;
  if (!moving_seen_ && prev_enc_) {
    // Still at the start: the gyro output is all bias.
    bias_sum_rad_ += angle;
    still_s_ += s.dt_s;
  }
  pending_raw_angle_rad_ += angle;
  pending_dt_s_ += s.dt_s;
  return true;
}

void GyroOdometry::startMoving() {
  moving_seen_ = true;
  if (still_s_ >= bias_cfg_.min_still_s) {
    bias_radps_ = bias_sum_rad_ / still_s_;
  }
  // A standstill shorter than min_still_s leaves the bias at zero; biasReady() tells the caller.
  bias_ready_ = still_s_ >= bias_cfg_.min_still_s;
  // Heading starts at zero when motion starts: what was integrated while still was bias.
  pending_raw_angle_rad_ = 0.0;
  pending_dt_s_ = 0.0;
}

void GyroOdometry::reestimateBias(bool still) {
  // After a resume the bias drifted while the estimator was down: re-estimated at the next standstill.
  if (!still) {
    rest_angle_rad_ = rest_s_ = 0.0;
    return;
  }
  rest_angle_rad_ += pending_raw_angle_rad_;
  rest_s_ += pending_dt_s_;
  if (rest_s_ >= bias_cfg_.min_still_s) {
    bias_radps_ = rest_angle_rad_ / rest_s_;
    bias_ready_ = true;
    awaiting_bias_ = false;
  }
}

CartPose GyroOdometry::update(const EncoderSample& s) {
  CartPose out;
  out.time_us = s.time_us;
  out.method = Method::kGyro;
  if (!prev_enc_) {
    prev_enc_ = s;
    pending_raw_angle_rad_ = 0.0;
    pending_dt_s_ = 0.0;
    out.valid = false;
    return out;
  }
  const int64_t dl = satSub(s.left_count, prev_enc_->left_count);
  const int64_t dr = satSub(s.right_count, prev_enc_->right_count);
  const double dt = usToSeconds(satSub(s.time_us, prev_enc_->time_us));
  prev_enc_ = s;
  if (!moving_seen_ && (dl != 0 || dr != 0)) startMoving();
  const BodyIncrement enc = bodyIncrement(wheelTravel(dl, dr, geom_), geom_.separation_m);
  const double ds = enc.ds_m;
  double dyaw = 0.0;
  if (moving_seen_ && across_gap_) {
    // The step across a restart's gap: the gyro samples of most of it were never seen; the encoders' cumulative
    // counts give its heading change (their differential).
    dyaw = enc.dyaw_rad;
  } else if (moving_seen_) {
    // Eq. 5: heading change from the bias-corrected (and scale-corrected) gyro over the encoder interval.
    dyaw = cal_.scale_factor * (pending_raw_angle_rad_ - bias_radps_ * pending_dt_s_);
  }
  if (awaiting_bias_ && !across_gap_) reestimateBias(dl == 0 && dr == 0);
  across_gap_ = false;
  pending_raw_angle_rad_ = 0.0;
  pending_dt_s_ = 0.0;
  pose_ = deadReckonStep(pose_, ds, dyaw);
  distance_m_ += ds;

  out.x_m = pose_.x_m;
  out.y_m = pose_.y_m;
  out.yaw_rad = pose_.yaw_rad;
  out.forward_speed_mps = dt > 0 ? ds / dt : 0.0;
  out.yaw_rate_radps = have_gyro_ ? cal_.scale_factor * (last_rate_radps_ - bias_radps_) : 0.0;
  out.distance_m = distance_m_;
  // Valid once the heading can be trusted: the bias estimated at a standstill (and, after a resume, re-estimated at
  // one since), with gyro data once moving.
  out.valid = moving_seen_ ? have_gyro_ && biasReady() : still_s_ >= bias_cfg_.min_still_s;
  return out;
}

void WheelOdometry::save(StateWriter& w) const {
  w.optEncoder(prev_);
  w.f64(pose_.x_m), w.f64(pose_.y_m), w.f64(pose_.yaw_rad), w.f64(distance_m_);
}

bool WheelOdometry::restore(StateReader& r) {
  prev_ = r.optEncoder();
  pose_.x_m = r.f64(), pose_.y_m = r.f64(), pose_.yaw_rad = r.f64(), distance_m_ = r.f64();
  return r.ok();
}

void GyroOdometry::save(StateWriter& w) const {
  w.optEncoder(prev_enc_);
  w.f64(pose_.x_m), w.f64(pose_.y_m), w.f64(pose_.yaw_rad), w.f64(distance_m_);
  w.boolean(moving_seen_), w.boolean(bias_ready_ && !awaiting_bias_);
  w.f64(bias_sum_rad_), w.f64(still_s_), w.f64(bias_radps_);
  w.f64(pending_raw_angle_rad_), w.f64(pending_dt_s_), w.f64(last_rate_radps_), w.boolean(have_gyro_);
}

bool GyroOdometry::restore(StateReader& r) {
  prev_enc_ = r.optEncoder();
  pose_.x_m = r.f64(), pose_.y_m = r.f64(), pose_.yaw_rad = r.f64(), distance_m_ = r.f64();
  moving_seen_ = r.boolean(), bias_ready_ = r.boolean();
  bias_sum_rad_ = r.f64(), still_s_ = r.f64(), bias_radps_ = r.f64();
  pending_raw_angle_rad_ = r.f64(), pending_dt_s_ = r.f64(), last_rate_radps_ = r.f64(), have_gyro_ = r.boolean();
  // Still at the start: the standstill's bias estimate simply continues. Moving: the gap's heading comes from the
  // encoders and the bias is re-estimated at the next standstill.
  across_gap_ = moving_seen_;
  awaiting_bias_ = moving_seen_;
  rest_angle_rad_ = rest_s_ = 0.0;
  return r.ok();
}

}  // namespace mocart
