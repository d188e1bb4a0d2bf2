#include "mocart/core/kalman.hpp"

#include <cmath>

namespace mocart {

SpeedKalman::SpeedKalman(SpeedKalmanConfig c) : cfg_(c) {
  P_(kSpeed, kSpeed) = c.initial_speed_sd_mps * c.initial_speed_sd_mps;
}

Eigen::Matrix2d SpeedKalman::transition(double dt_s) {
  Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
  if (dt_s > 0.0) F(kDistance, kSpeed) = dt_s;
  return F;
}

void SpeedKalman::predict(double dt_s) {
  if (!(dt_s > 0.0)) return;
  const Eigen::Matrix2d F = transition(dt_s);
  // Discrete white-noise acceleration: Q = q * [dt^3/3, dt^2/2; dt^2/2, dt].
  const double q = cfg_.accel_noise_mps2 * cfg_.accel_noise_mps2;
  Eigen::Matrix2d Q;
  Q << dt_s * dt_s * dt_s / 3.0, dt_s * dt_s / 2.0, dt_s * dt_s / 2.0, dt_s;
  x_ = predictState(x_, dt_s);
  P_ = F * P_ * F.transpose() + q * Q;
}

void SpeedKalman::resetSpeed(double v_mps, double sd_mps) {
  x_(kSpeed) = v_mps;
  P_(kDistance, kSpeed) = P_(kSpeed, kDistance) = 0.0;
  P_(kSpeed, kSpeed) = sd_mps * sd_mps;
}

void SpeedKalman::reset(double s_m, double v_mps, double s_sd_m, double v_sd_mps) {
  x_ << s_m, v_mps;
  P_.setZero();
  P_(kDistance, kDistance) = s_sd_m * s_sd_m;
  P_(kSpeed, kSpeed) = v_sd_mps * v_sd_mps;
}

bool SpeedKalman::updateSpeed(double v_mps) { return updateSpeed(v_mps, cfg_.speed_meas_noise_mps); }

bool SpeedKalman::updateSpeed(double v_mps, double sd_mps) {
  if (!std::isfinite(v_mps) || !(sd_mps > 0.0)) return false;
  // H = speedRow() selects the speed: H P H^T is its variance and P H^T its column.
  const double innovation = v_mps - predictSpeed(x_);
  const double S = P_(kSpeed, kSpeed) + sd_mps * sd_mps;
  last_nis_ = std::abs(innovation) / std::sqrt(S);
  if (last_nis_ > cfg_.gate_sigma) return false;
  const Eigen::Vector2d K = P_.col(kSpeed) / S;
  x_ += K * innovation;
  // Joseph form keeps P symmetric and positive.
  Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity();
  IKH(kDistance, kSpeed) -= K(kDistance);
  IKH(kSpeed, kSpeed) -= K(kSpeed);
  P_ = IKH * P_ * IKH.transpose() + (sd_mps * sd_mps) * K * K.transpose();
  return true;
}

}  // namespace mocart
