// The fused method: an extended Kalman filter over the cart's planar pose, the gyro bias, the residual gyro scale
// error, the wheels' distance scale error, the encoder heading's drift and scale errors and the foot-referenced
// speed's own scale error (FusedState). The gyro (bias- and scale-corrected, EstimatorConfig::gyro) and the
// encoder distance propagate it; the encoder heading (weak: scrubbing and rolling noise), the foot-referenced speed
// (mocap, when a planted foot is seen) and zero-velocity updates (whenever the encoders stand still) measure it.
// Every pose carries the (x, y, yaw) covariance. The filter keeps a compact history from which finish() makes the
// fixed-interval (Rauch-Tung-Striebel) smoothed poses (docs/fused.md).
#pragma once

#include "mocart/core/fixed_markers.hpp"
#include "mocart/core/foot_reference.hpp"
#include "mocart/core/odometry.hpp"
#include "mocart/core/rts.hpp"
#include "mocart/core/samples.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace mocart {

struct EndConstraint;  // loop_closure.hpp
struct FiducialFrame;  // fused_models.hpp

/// The filter's own noise figures (the session file's `estimator.fused:` section). The gyro's come from `gyro:`; the
/// rolling noise and what calibration leaves unknown from OdometryUncertainty (`cart:`, `gyro:`), as they describe
/// the hardware and the gyro method's closed-path model uses them too. The defaults are deliberately conservative, for
/// a cart nobody has calibrated (docs/fused.md, "Noise figures"): larger than what a cart measured by mocart-calibrate
/// shows, so that the covariance contains the error of an uncalibrated cart; mocart-calibrate writes the fitted figures
/// into the session file.
struct FusedConfig {
  double scrub_fraction = 0.05;       ///< s.d. of the encoder heading's fractional error in turns (scrubbing)
  double foot_speed_noise_mps = 0.1;  ///< s.d. of a 1 s mean of foot-referenced speeds about their bias, m/s
  /// The foot-referenced speed's own scale error (heel-strike slip makes the stance foot read the cart slow): the
  /// prior mean (fraction: foot speed / true speed - 1; mocart-calibrate fits it) and s.d. of state kFfootBias. The
  /// foot speed measures (1 + wheel scale)(1 + this) times the encoder speed, so a slip the filter is not told about
  /// cannot pull the wheel scale further than this s.d. allows. The default s.d. is conservative: the paper's raw
  /// foot-referenced method read 3.8 % short, a bias of that order.
  double foot_speed_bias = 0.0;
  double foot_speed_bias_sd = 0.05;
  double zupt_still_s = 0.5;  ///< encoders still this long: zero-velocity updates until they move, s
};

/// State indices.
enum FusedState : int {
  kFx = 0,
  kFy = 1,
  kFyaw = 2,
  kFbias = 3,
  kFgyroScale = 4,
  kFwheelScale = 5,
  kFencDrift = 6,
  kFfootBias = 7,
  kFencScale = 8
};
constexpr int kFusedStates = 9;

struct FusedCounters {
  int64_t zupt_updates = 0;     ///< zero-velocity (gyro bias) updates applied
  int64_t stops = 0;            ///< standstills long enough for zero-velocity updates
  int64_t heading_updates = 0;  ///< encoder-heading updates
  int64_t foot_updates = 0;     ///< foot-referenced speed updates
  int64_t smoother_knots = 0;   ///< steps the smoother keeps in full (the rest keep only the state)
  // Fiducials (docs/fiducials.md): counted per marker observation taken for a fix.
  int64_t fiducial_fixes = 0;      ///< fiducial markers used as absolute fixes
  int64_t fiducial_outliers = 0;   ///< innovation beyond the gate (alone, or against the frame's other fiducials)
  int64_t fiducial_unseeable = 0;  ///< seen where the estimate says the cameras cannot see it
  int64_t fiducial_late = 0;       ///< not applied: before the first encoder sample, or its frame too far from a step
  int64_t fiducial_recoveries =
      0;  ///< a consistent cluster the estimate rejected 5 rounds in a row: the pose reset to it
};

class FusedFilter {
 public:
  using Vec = Eigen::Matrix<double, kFusedStates, 1>;
  using Mat = Eigen::Matrix<double, kFusedStates, kFusedStates>;

  /// The gyro scale, wheel scale, encoder drift and encoder scale states start from what calibration left unknown
  /// (uncertainty). The drift and the encoder scale are estimated so that the encoders' heading errors are not taken
  /// for a gyro bias or scale error.
  FusedFilter(WheelGeometry wheels, GyroCalibration gyro, OdometryUncertainty uncertainty, FusedConfig cfg,
              FootConfig foot, bool keep_history = true);

  /// Gyro samples in time order, before the encoder sample that ends their interval. False if unusable.
  bool addGyro(const GyroSample& g);
  /// Encoder samples in time order: one filter step over the interval since the previous one. Returns its pose.
  CartPose update(const EncoderSample& e, bool rebase);
  /// A mocap frame: the owned foot-referenced method measures the forward speed when a foot is planted; surveyed
  /// fiducials in it (setFiducials) are taken as absolute fixes of the pose at the next encoder step.
  void addMocap(const MocapFrame& f);
  /// The survey and the fix parameters (EstimatorConfig::fiducials). No markers, or use_fixes false: no fixes.
  void setFiducials(const FiducialConfig& f);
  /// The smoothed pose of every step so far (fixed interval, every input before and after each instant).
  std::vector<CartPose> smoothed() const;
  /// smoothed() with one more measurement at the last step, the end constraint of a closed path
  /// (loop_closure.hpp: position and heading back at the start within its noise); method kFusedClosed.
  /// Empty if there is no history.
  std::vector<CartPose> closedSmoothed(const EndConstraint& c) const;

  const Vec& state() const { return x_; }
  const Mat& covariance() const { return P_; }
  const FusedCounters& counters() const { return counters_; }
  bool biasKnown() const { return bias_known_; }
  /// Bytes of history kept so far (smoother).
  size_t historyBytes() const;
  /// Resumable state: x, P, the last encoder sample, the gyro, standstill and measurement windows and the owned foot
  /// method, not the smoother's history. The first step after a restore spans the gap: its heading change comes from
  /// the encoder differential (the gyro missed it), the bias and heading variances grow by the gap's random walks,
  /// and the bias counts as known again only when its s.d. is back under the validity threshold.
  void save(StateWriter& w) const;
  bool restore(StateReader& r);

 private:
  /// One encoder step's inputs: its duration, the wheels' travel and the body increment they make, the raw gyro
  /// angle and time since the previous step, and what kind of step it is.
  struct StepInputs {
    double dt = 0.0;
    WheelTravel wheels;
    BodyIncrement enc;
    double gyro_angle_rad = 0.0, gyro_dt_s = 0.0;
    bool rebase = false;
    bool across_gap = false;  // the first step after a resume
    bool still = false;       // the encoders did not move
    bool zupt = false;        // still long enough for zero-velocity updates
  };
  struct FiducialObs;
  struct FixRound;  // a fiducial round's innovations and Jacobians (fused.cpp)

  CartPose pose(int64_t time_us, bool valid) const;
  void measure(const Eigen::Matrix<double, 1, kFusedStates>& H, double innovation, double R);
  void record(int64_t time_us, bool measured, const CartPose& p);
  /// The first encoder sample: the origin, nothing to propagate.
  CartPose firstStep(const EncoderSample& e);
  /// The step's inputs from the sample and the gyro since the previous one; keeps the standstill time.
  StepInputs beginStep(const EncoderSample& e, bool rebase);
  /// The time update over the step (fused_models.hpp's transitions); returns the step's distance and heading change.
  BodyIncrement predict(const StepInputs& s);
  /// The measurement updates of a step, each true if it updated the state.
  bool zuptUpdate(const StepInputs& s);
  bool headingUpdate(const StepInputs& s);
  bool footSpeedUpdate(const StepInputs& s);
  /// The step's output pose, recorded for the smoother.
  CartPose stepPose(int64_t time_us, const StepInputs& s, const BodyIncrement& step, bool measured);
  /// The encoder heading's variance from the wheels' rolling noise over abs_travel_m (both wheels' |travel|), rad^2.
  double rollHeadingVar(double abs_travel_m) const;
  /// The pending fiducial observations as one joint fix at the encoder step ending at t_us (ds, dyaw over dt).
  bool applyFixes(int64_t t_us, double ds, double dyaw, double dt);
  /// The seeable markers' innovations and Jacobians at the frame's pose.
  FixRound predictFixes(const std::vector<FiducialObs>& obs, const FiducialFrame& frame);
  /// Drops the round's outliers (or counts a lost round); false if nothing is left to apply.
  bool gateFixes(FixRound& round);
  /// Lost for kRecoverRounds rounds: the pose covariance widened to the round's innovations.
  void widenPoseToFixes(const FixRound& round);
  void applyJointFix(const FixRound& round);

  WheelGeometry wheels_;
  GyroCalibration gyro_;
  OdometryUncertainty uncertainty_;
  FusedConfig cfg_;
  FootReferenced foot_;
  bool keep_history_;
  Vec x_ = Vec::Zero();
  Mat P_ = Mat::Zero();
  std::optional<EncoderSample> prev_;
  // Gyro since the last encoder sample (raw units: angle, time).
  double gyro_angle_rad_ = 0.0, gyro_dt_s_ = 0.0, last_rate_radps_ = 0.0;
  bool have_gyro_ = false;
  bool bias_known_ = false;
  bool across_gap_ = false;  // restored: the next step spans the restart's gap
  double distance_m_ = 0.0;
  // Standstill.
  double still_s_ = 0.0;
  bool stop_counted_ = false;
  double zupt_angle_rad_ = 0.0, zupt_dt_s_ = 0.0;  // batched zero-velocity measurement
  // Encoder heading window.
  double win_enc_yaw_rad_ = 0.0, win_gyro_rad_ = 0.0, win_gyro_dt_s_ = 0.0, win_abs_travel_m_ = 0.0;
  double win_dist_m_ = 0.0;
  // Foot speed window.
  double foot_sum_mps_ = 0.0, foot_dt_s_ = 0.0, foot_enc_m_ = 0.0;
  int foot_n_ = 0;
  // Smoother history: full steps (knots) in an RTS smoother, the state only in between.
  struct Light {
    int64_t time_us;
    float speed_mps, yaw_rate_radps;
    double distance_m;
    Vec x;
    bool valid;
    int32_t knot;  // index of the last knot at or before this step
  };
  RtsSmoother<kFusedStates> rts_;
  std::vector<Light> light_;
  Mat F_acc_ = Mat::Identity();  // transition since the last knot
  Vec x_prior_ = Vec::Zero();
  Mat P_prior_ = Mat::Zero();
  int steps_since_knot_ = 0;
  FusedCounters counters_;
  // Fiducials: the survey, its labels' indices, the last frame layout's marker -> survey index (-1: none).
  FiducialConfig fid_;
  bool fixes_on_ = false;
  std::unordered_map<std::string, int32_t> fid_index_;
  std::vector<std::string> fid_frame_labels_;
  std::vector<int32_t> fid_frame_index_;
  struct FiducialObs {
    int32_t index;      // into fid_.markers
    Eigen::Vector2d z;  // seen position in the cart frame (x, y), m
  };
  std::vector<FiducialObs> fid_pending_;  // the last due frame's fiducials, applied at the next encoder step
  int64_t fid_pending_us_ = 0;
  std::optional<int64_t> fid_last_round_us_;  // the frame of the last fix round
  bool fixed_this_step_ = false;
  int fid_lost_rounds_ = 0;                         // rounds in a row of a consistent cluster the estimate rejected
  std::vector<std::pair<int32_t, Vec>> fix_jumps_;  // smoother knots with a fix: (knot, posterior - prior)
};

}  // namespace mocart
