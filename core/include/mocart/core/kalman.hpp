// A two-state (distance, speed) constant-velocity Kalman filter for the foot-referenced method.
#pragma once

#include <Eigen/Core>

namespace mocart {

struct SpeedKalmanConfig {
  double accel_noise_mps2 = 1.5;       ///< s.d. of the white acceleration driving the speed, m/s^2 (process noise)
  double speed_meas_noise_mps = 0.12;  ///< s.d. of one foot speed measurement, m/s
  double gate_sigma = 3.0;             ///< reject a measurement whose innovation exceeds this many s.d.
  double initial_speed_sd_mps = 0.05;  ///< s.d. of the initial speed (the cart starts still), m/s
};

/// State x = [s, v]: distance along the path (m) and forward speed (m/s).
class SpeedKalman {
 public:
  /// Index of each state in x, and of its row and column in the covariance P.
  enum StateIndex : int {
    kDistance = 0,  ///< s, m
    kSpeed = 1,     ///< v, m/s
  };

  explicit SpeedKalman(SpeedKalmanConfig c);
  /// Time update over dt seconds (constant-velocity model, white acceleration noise).
  void predict(double dt_s);
  /// The transition predict(dt_s) applies to the state: [1 dt; 0 1] (identity for dt <= 0), the Jacobian of
  /// predictState.
  static Eigen::Matrix2d transition(double dt_s);
  /// The state x predicted over dt_s: constant velocity.
  static Eigen::Vector2d predictState(const Eigen::Vector2d& x, double dt_s) { return transition(dt_s) * x; }
  /// The speed measurement's prediction h(x) = v ...
  static double predictSpeed(const Eigen::Vector2d& x) { return x(kSpeed); }
  /// ... and its Jacobian H = [0 1].
  static Eigen::RowVector2d speedRow() {
    Eigen::RowVector2d H = Eigen::RowVector2d::Zero();
    H(kSpeed) = 1.0;
    return H;
  }
  /// Measurement update with a speed measurement (m/s). Returns false if gated out.
  bool updateSpeed(double v_mps);
  /// Same, with a caller-given measurement s.d. (m/s).
  bool updateSpeed(double v_mps, double sd_mps);
  /// Re-initialise the speed (m/s) with the given s.d., keeping the distance; clears its correlations.
  void resetSpeed(double v_mps, double sd_mps);
  /// Re-initialise the whole state (a filter that starts when the first consistent measurements arrive).
  void reset(double s_m, double v_mps, double s_sd_m, double v_sd_mps);
  double distance() const { return x_(kDistance); }
  /// x, indexed by StateIndex.
  const Eigen::Vector2d& state() const { return x_; }
  double speed() const { return x_(kSpeed); }
  /// P, indexed by StateIndex: covariance()(kDistance, kDistance) is the distance variance, m^2.
  const Eigen::Matrix2d& covariance() const { return P_; }
  /// Set x and P as state() and covariance() gave them (a resumed checkpoint).
  void setState(const Eigen::Vector2d& x, const Eigen::Matrix2d& P) { x_ = x, P_ = P; }
  /// Normalised innovation of the last update attempt (in s.d.).
  double lastInnovationSigma() const { return last_nis_; }

 private:
  SpeedKalmanConfig cfg_;
  Eigen::Vector2d x_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d P_ = Eigen::Matrix2d::Zero();
  double last_nis_ = 0.0;
};

}  // namespace mocart
