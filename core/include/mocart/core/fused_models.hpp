// The fused filter's models as pure functions, so that each can be checked on its own: every transition takes the
// state before an encoder step and returns the state after it with its Jacobian F = dx'/dx; every measurement takes
// the state and returns the innovation (measured minus predicted) with the Jacobian H of the prediction. FusedFilter
// (fused.cpp) propagates and updates with exactly these; the unit tests compare every Jacobian with finite
// differences of its function. The noise figures stay with the filter: they are configuration, not model.
#pragma once

#include "mocart/core/fused.hpp"
#include "mocart/core/odometry.hpp"

#include <Eigen/Core>

#include <cmath>

namespace mocart {

using FusedVec = Eigen::Matrix<double, kFusedStates, 1>;
using FusedMat = Eigen::Matrix<double, kFusedStates, kFusedStates>;
using FusedRow = Eigen::Matrix<double, 1, kFusedStates>;
using FusedRows2 = Eigen::Matrix<double, 2, kFusedStates>;

/// The columns of a step's noise Jacobian G: the noise on the distance and on the heading change.
enum FusedStepNoise : int { kNoiseDs = 0, kNoiseDyaw = 1 };
constexpr int kFusedStepNoises = 2;

/// One encoder step: the state after it, F = dx'/dx, G = dx'/d(distance noise, heading change noise), and the step's
/// distance and heading change.
struct FusedTransition {
  FusedVec x = FusedVec::Zero();
  FusedMat F = FusedMat::Identity();
  Eigen::Matrix<double, kFusedStates, kFusedStepNoises> G =
      Eigen::Matrix<double, kFusedStates, kFusedStepNoises>::Zero();
  double ds_m = 0.0;
  double dyaw_rad = 0.0;
};

namespace fused_detail {
/// x moved by ds along the mean heading (yaw + dyaw / 2) and turned by dyaw, where ds = (1 + wheel scale) enc_ds:
/// the Jacobian entries of the position both kinds of step share.
inline FusedTransition arcStep(const FusedVec& x, double ds, double dyaw, double enc_ds_m) {
  FusedTransition t;
  t.ds_m = ds;
  t.dyaw_rad = dyaw;
  const double mid = x(kFyaw) + 0.5 * dyaw;
  const double c = std::cos(mid), s = std::sin(mid);
  t.F(kFx, kFyaw) = -ds * s;
  t.F(kFy, kFyaw) = ds * c;
  t.F(kFx, kFwheelScale) = c * enc_ds_m;
  t.F(kFy, kFwheelScale) = s * enc_ds_m;
  t.G(kFx, kNoiseDs) = c;
  t.G(kFy, kNoiseDs) = s;
  t.G(kFx, kNoiseDyaw) = -0.5 * ds * s;
  t.G(kFy, kNoiseDyaw) = 0.5 * ds * c;
  t.G(kFyaw, kNoiseDyaw) = 1.0;
  t.x = x;
  t.x(kFx) += ds * c;
  t.x(kFy) += ds * s;
  t.x(kFyaw) += dyaw;
  return t;
}
}  // namespace fused_detail

/// Standing still: nothing moves (F = I, G = 0); only the bias's random walk grows the covariance.
inline FusedTransition fusedStillStep(const FusedVec& x) {
  FusedTransition t;
  t.x = x;
  return t;
}

/// The gyro step: heading change scale_factor (1 + gyro scale)(angle - bias dt) from the raw gyro angle over dt_s,
/// distance (1 + wheel scale) enc_ds along the mean heading.
inline FusedTransition fusedGyroStep(const FusedVec& x, double angle_rad, double dt_s, double scale_factor,
                                     double enc_ds_m) {
  const double sf = scale_factor;
  const double g = 1.0 + x(kFgyroScale);
  const double u = angle_rad - x(kFbias) * dt_s;
  const double dyaw = sf * g * u;
  const double ds = (1.0 + x(kFwheelScale)) * enc_ds_m;
  FusedTransition t = fused_detail::arcStep(x, ds, dyaw, enc_ds_m);
  const double c = t.G(kFx, kNoiseDs), s = t.G(kFy, kNoiseDs);  // cos, sin of the mean heading
  // The heading change's dependence on the bias and the gyro scale, and through the mean heading the position's.
  const double dyaw_db = -sf * g * dt_s, dyaw_dg = sf * u;
  t.F(kFx, kFbias) = -0.5 * ds * s * dyaw_db;
  t.F(kFy, kFbias) = 0.5 * ds * c * dyaw_db;
  t.F(kFx, kFgyroScale) = -0.5 * ds * s * dyaw_dg;
  t.F(kFy, kFgyroScale) = 0.5 * ds * c * dyaw_dg;
  t.F(kFyaw, kFbias) = dyaw_db;
  t.F(kFyaw, kFgyroScale) = dyaw_dg;
  return t;
}

/// The step across a restart's gap (the gyro saw only its end): heading change the encoders' differential,
/// distance (1 + wheel scale) times the encoders'.
inline FusedTransition fusedEncoderStep(const FusedVec& x, const BodyIncrement& enc) {
  return fused_detail::arcStep(x, (1.0 + x(kFwheelScale)) * enc.ds_m, enc.dyaw_rad, enc.ds_m);
}

/// A scalar measurement at x: the innovation z - h(x) and H = dh/dx.
struct FusedScalarFit {
  double innovation = 0.0;
  FusedRow H = FusedRow::Zero();
};

/// Standing still: the raw gyro angle over dt_s is the bias's alone, h = bias dt.
inline FusedScalarFit zuptMeasurement(const FusedVec& x, double angle_rad, double dt_s) {
  FusedScalarFit m;
  m.H(kFbias) = dt_s;
  m.innovation = angle_rad - x(kFbias) * dt_s;
  return m;
}

/// What the encoder-heading measurement sums over its window of wheel travel.
struct HeadingWindow {
  double enc_yaw_rad = 0.0;  ///< the encoders' heading change
  double gyro_rad = 0.0;     ///< the raw gyro angle
  double gyro_dt_s = 0.0;    ///< the gyro's time
  double dist_m = 0.0;       ///< the encoders' distance
};

/// The encoder heading change over the window: the corrected gyro's, scaled by the encoders' own scale error (the
/// separation's) and drifting by the diameter ratio's per metre:
/// h = (1 + enc scale) scale_factor (1 + gyro scale)(gyro angle - bias dt) + drift dist.
inline FusedScalarFit encoderHeadingMeasurement(const FusedVec& x, const HeadingWindow& w, double scale_factor) {
  const double sf = scale_factor;
  const double g = 1.0 + x(kFgyroScale), es = 1.0 + x(kFencScale);
  const double u = w.gyro_rad - x(kFbias) * w.gyro_dt_s;
  FusedScalarFit m;
  m.H(kFbias) = -es * sf * g * w.gyro_dt_s;
  m.H(kFgyroScale) = es * sf * u;
  m.H(kFencScale) = sf * g * u;
  m.H(kFencDrift) = w.dist_m;
  m.innovation = w.enc_yaw_rad - es * sf * g * u - x(kFencDrift) * w.dist_m;
  return m;
}

/// The mean foot-referenced speed over a window against the encoder speed: the foot measures the true speed
/// (1 + wheel scale) enc_mps times its own bias (1 + foot bias), h = (1 + wheel scale)(1 + foot bias) enc_mps.
inline FusedScalarFit footSpeedMeasurement(const FusedVec& x, double foot_mps, double enc_mps) {
  const double k = 1.0 + x(kFwheelScale), b = 1.0 + x(kFfootBias);
  FusedScalarFit m;
  m.H(kFwheelScale) = b * enc_mps;
  m.H(kFfootBias) = k * enc_mps;
  m.innovation = foot_mps - k * b * enc_mps;
  return m;
}

/// The cart's pose when a fiducial frame was taken, back_s before the state's instant: the state's pose less that part
/// of the step's motion (constant speed v and turn rate w), and the position's derivative by the state's heading.
struct FiducialFrame {
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
  double dx_dyaw = 0.0, dy_dyaw = 0.0;  ///< d(x_m, y_m) / d(state yaw)
  double cos_yaw = 1.0, sin_yaw = 0.0;
};
inline FiducialFrame fiducialFrame(const FusedVec& x, double v_mps, double w_radps, double back_s) {
  FiducialFrame f;
  f.yaw_rad = x(kFyaw) - w_radps * back_s;
  const double mid = x(kFyaw) - 0.5 * w_radps * back_s;
  f.x_m = x(kFx) - v_mps * back_s * std::cos(mid);
  f.y_m = x(kFy) - v_mps * back_s * std::sin(mid);
  f.dx_dyaw = v_mps * back_s * std::sin(mid);
  f.dy_dyaw = -v_mps * back_s * std::cos(mid);
  f.cos_yaw = std::cos(f.yaw_rad);
  f.sin_yaw = std::sin(f.yaw_rad);
  return f;
}

/// The rows of a fiducial's measurement: its position in the cart frame.
enum FiducialRow : int { kFidX = 0, kFidY = 1 };

/// A surveyed marker's predicted position in the cart frame (x forward, y left) at the frame, and its Jacobian by
/// the state (through the frame's pose).
struct FiducialFit {
  Eigen::Vector2d predicted = Eigen::Vector2d::Zero();
  FusedRows2 H = FusedRows2::Zero();
};
inline FiducialFit fiducialMeasurement(const FiducialFrame& f, const Eigen::Vector2d& marker_world_m) {
  const double c = f.cos_yaw, s = f.sin_yaw;
  const double dx = marker_world_m.x() - f.x_m, dy = marker_world_m.y() - f.y_m;
  FiducialFit m;
  m.predicted = Eigen::Vector2d(c * dx + s * dy, -s * dx + c * dy);
  // d predicted / d(frame x, y, yaw), then the chain to the state's (x, y, yaw).
  const double dx_px = -c, dx_py = -s, dy_px = s, dy_py = -c;
  const double dx_yaw = m.predicted(kFidY), dy_yaw = -m.predicted(kFidX);
  m.H(kFidX, kFx) = dx_px, m.H(kFidX, kFy) = dx_py;
  m.H(kFidX, kFyaw) = dx_yaw + dx_px * f.dx_dyaw + dx_py * f.dy_dyaw;
  m.H(kFidY, kFx) = dy_px, m.H(kFidY, kFy) = dy_py;
  m.H(kFidY, kFyaw) = dy_yaw + dy_px * f.dx_dyaw + dy_py * f.dy_dyaw;
  return m;
}

}  // namespace mocart
