// Wheel odometry (paper Eq. 3-4) and gyro-enhanced odometry (Eq. 5).
#pragma once

#include "mocart/core/samples.hpp"
#include "mocart/core/state_bytes.hpp"

#include <optional>

namespace mocart {

/// Cart wheel geometry as configured (the estimator's belief, not the truth).
struct WheelGeometry {
  double left_diameter_m = 0.2032;   ///< rear-left wheel diameter, m
  double right_diameter_m = 0.2032;  ///< rear-right wheel diameter, m
  double counts_per_rev = 4096.0;    ///< encoder ticks per wheel revolution (after quadrature)
  double separation_m = 0.60;        ///< distance between the wheels' contact lines, m
};

/// Eq. 3: distance rolled by each wheel for given count increments.
struct WheelTravel {
  double left_m = 0.0;
  double right_m = 0.0;
};
WheelTravel wheelTravel(int64_t d_left_counts, int64_t d_right_counts, const WheelGeometry& g);

/// Eq. 3: forward distance and heading change of the cart centre from the wheel travels.
struct BodyIncrement {
  double ds_m = 0.0;      ///< (d_R + d_L) / 2
  double dyaw_rad = 0.0;  ///< (d_R - d_L) / b
};
BodyIncrement bodyIncrement(const WheelTravel& w, double separation_m);

/// Eq. 4: dead-reckoning step with the midpoint heading. Returns the new (x, y) for the given heading change.
struct Planar {
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
};
Planar deadReckonStep(const Planar& p, double ds_m, double dyaw_rad);

/// Eq. 3-4 over an encoder stream.
class WheelOdometry {
 public:
  explicit WheelOdometry(WheelGeometry g) : geom_(g) {}
  /// Returns the pose after this sample; always a value. The first sample sets the origin: its pose is valid, at
  /// (0, 0, 0) with zero speed.
  CartPose update(const EncoderSample& s);
  /// The counts jumped (a device restart): the next increments are taken from s; the pose carries on.
  void rebase(const EncoderSample& s) {
    if (prev_) prev_ = s;
  }
  /// Resumable state (the last sample used, the pose, the distance). After restore, the first sample gives the step
  /// across the gap from the cumulative counts: distance exact, heading from the encoder differential.
  void save(StateWriter& w) const;
  bool restore(StateReader& r);

 private:
  WheelGeometry geom_;
  std::optional<EncoderSample> prev_;
  Planar pose_;
  double distance_m_ = 0.0;
};

/// Gyro bias estimated while the cart stands still at the start (zero encoder motion).
struct GyroBiasConfig {
  double min_still_s = 1.0;  ///< minimum standstill that gives a usable bias estimate, s
};

/// The yaw gyro as the estimator believes it to be (the session file's `gyro:` section; mocart-calibrate measures
/// it). The defaults are the simulated gyro's data sheet (docs/simulation.md), not a calibration.
struct GyroCalibration {
  double scale_factor = 1.0;  ///< true rate = scale_factor * (measured rate - bias)
  /// The noise defaults are conservative, for a MEMS gyro nobody has measured (mocart-calibrate --still fits them).
  double arw_rad_per_sqrt_s = 5.0e-4;                 ///< angle random walk (white rate noise), rad/sqrt(s)
  double rate_random_walk_radps_per_sqrt_s = 4.0e-5;  ///< bias random walk, rad/s/sqrt(s)
  double turn_on_bias_sd_radps = 1.0e-3;              ///< s.d. of the bias before any standstill, rad/s
};

/// What is still unknown about the cart and the gyro after calibration (`cart:` and `gyro:`; mocart-calibrate fits
/// these too): the rolling noise and the s.d. of the errors WheelGeometry and GyroCalibration leave. They describe
/// the hardware, not one method, so every method that models its odometry errors reads them here (the fused filter's
/// priors, the gyro track's closed-path model). The defaults are conservative, for a cart nobody has calibrated.
struct OdometryUncertainty {
  double roll_noise_m_per_sqrt_m = 2.0e-3;  ///< random rolling error of each wheel, m per sqrt(m) rolled
  double distance_scale_sd = 0.02;          ///< s.d. of the distance scale error left after `cart:`, fraction
  /// S.d. of the wheel diameter ratio error left after `cart:` (right/left - 1): the encoder heading drifts by it /
  /// separation per metre.
  double diameter_ratio_sd = 0.005;
  /// S.d. of the wheel separation's error left after `cart:` (the contact lines of real tyres are not where the
  /// drawing puts them): every encoder heading change is off by that fraction.
  double separation_sd = 0.01;
  double gyro_scale_sd = 0.01;  ///< s.d. of the gyro scale error left after `gyro:`, fraction
};

/// Where the gyro method's bias estimate stands.
enum class GyroBiasState : int8_t {
  kEstimating = 0,  ///< standing still at the start for less than min_still_s, or after a resume until a standstill
  kKnown = 1,       ///< estimated at a standstill of at least min_still_s
  kMissed = 2,      ///< the cart moved before a standstill of min_still_s: this session has no bias (poses invalid)
};

/// Eq. 5: heading from the bias-corrected gyro, distance from the encoders.
class GyroOdometry {
 public:
  GyroOdometry(WheelGeometry g, GyroBiasConfig b, GyroCalibration cal = {}) : geom_(g), bias_cfg_(b), cal_(cal) {}
  /// Feed gyro samples in time order. Returns false if the sample was rejected (invalid or non-finite).
  bool addGyro(const GyroSample& s);
  /// Feed encoder samples in time order (after every gyro sample up to the same instant). Returns the pose after
  /// this sample; always a value. The first sample sets the origin and gives a pose marked not valid; later poses are
  /// valid once the heading can be trusted: the bias estimated at the initial standstill (min_still_s; a session
  /// that starts moving never has one), with gyro data; after a restore, once re-estimated at a standstill.
  CartPose update(const EncoderSample& s);
  /// As WheelOdometry::rebase; the gyro keeps integrating the heading across the jump.
  void rebase(const EncoderSample& s) {
    if (prev_enc_) prev_enc_ = s;
  }
  double bias() const { return bias_radps_; }
  /// The bias has been estimated at a standstill (and, after a resume, re-estimated at a standstill since).
  bool biasReady() const { return bias_ready_ && !awaiting_bias_; }
  GyroBiasState biasState() const {
    if (biasReady() || (!moving_seen_ && still_s_ >= bias_cfg_.min_still_s)) return GyroBiasState::kKnown;
    return !moving_seen_ || awaiting_bias_ ? GyroBiasState::kEstimating : GyroBiasState::kMissed;
  }
  /// The bias in use, rad/s; while still at the start, the mean so far (what it becomes when the cart moves).
  double biasEstimate() const { return !moving_seen_ && still_s_ > 0.0 ? bias_sum_rad_ / still_s_ : bias_radps_; }
  /// Resumable state. After restore the first encoder step (across the gap, no gyro data for it) takes its heading
  /// from the encoder differential; a method that had started moving then waits for the next standstill of
  /// min_still_s to re-estimate the bias, its poses not valid until then.
  void save(StateWriter& w) const;
  bool restore(StateReader& r);
  double stillTime() const { return still_s_; }

 private:
  /// The first motion: the standstill's mean rate becomes the bias (if it was long enough), the heading starts.
  void startMoving();
  /// After a resume: the bias from the current standstill once it lasts min_still_s (still: the encoders did not move
  /// in this step; a move starts the standstill again).
  void reestimateBias(bool still);

  WheelGeometry geom_;
  GyroBiasConfig bias_cfg_;
  GyroCalibration cal_;
  std::optional<EncoderSample> prev_enc_;
  Planar pose_;
  double distance_m_ = 0.0;
  // Bias estimation during the initial standstill.
  bool moving_seen_ = false;
  bool bias_ready_ = false;
  double bias_sum_rad_ = 0.0;  // sum of angle while still
  double still_s_ = 0.0;       // time accumulated while still
  double bias_radps_ = 0.0;
  // Heading integration (bias-corrected) since the last encoder sample.
  double pending_raw_angle_rad_ = 0.0;
  double pending_dt_s_ = 0.0;
  double last_rate_radps_ = 0.0;
  bool have_gyro_ = false;
  // After a resume (restore): the next step spans the gap; the bias waits for a standstill.
  bool across_gap_ = false;
  bool awaiting_bias_ = false;
  double rest_angle_rad_ = 0.0;  // raw angle and time of the current standstill, while awaiting the bias
  double rest_s_ = 0.0;
};

}  // namespace mocart
