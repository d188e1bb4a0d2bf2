// A simulated capture session with exact ground truth: the cart's motion along a path, a subject walking ahead of
// it with foot and pelvis markers, and physically motivated error models for each sensor. Every parameter has a
// unit and a default; the defaults make the paper's methods land near the paper's figures (docs/simulation.md).
// Seeded: the same seed and configuration give the same data bit for bit; each sensor has its own random stream,
// so a driver can generate only its own sensor.
#pragma once

#include "mocart/core/fixed_markers.hpp"
#include "mocart/core/odometry.hpp"
#include "mocart/core/samples.hpp"
#include "mocart/sim/path.hpp"
#include "mocart/sim/rng.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace mocart::sim {

/// How the cart is pushed along the path.
struct MotionConfig {
  double cruise_speed_mps = 1.25;  ///< walking speed on straights, m/s
  double turn_speed_mps = 0.8;     ///< speed through corners, m/s
  double accel_mps2 = 0.6;         ///< speed changes at most this fast, m/s^2
  double still_start_s = 5.0;      ///< standstill before moving (gyro bias estimation), s
  double still_end_s = 2.0;        ///< standstill after stopping, s
  double speed_ripple = 0.03;      ///< speed modulation at the step frequency, fraction of speed
  /// Extra legs after the first: drive to these arc lengths in turn (a negative direction is backward motion), m.
  std::vector<double> extra_targets_m;
  double pause_between_legs_s = 1.0;  ///< standstill between legs, s
};

/// The subject walking ahead of the cart (markers: heel, instep, toe on both feet, pelvis).
struct GaitConfig {
  double lead_m = 1.6;                     ///< subject's pelvis ahead of the cart origin along the path, m
  double step_length_m = 0.70;             ///< distance between successive foot placements, m
  double step_width_m = 0.18;              ///< lateral distance between the feet, m
  double swing_clearance_m = 0.06;         ///< peak lift of the swing foot, m
  double slip_mean_m = 0.025;              ///< heel-strike slip: the new stance foot still slides forward this far, m
  double slip_sd_m = 0.008;                ///< step-to-step s.d. of the slip, m
  double slip_travel_m = 0.40;             ///< pelvis travel over which the slip happens after contact, m
  double strike_vibration_m = 0.0015;      ///< amplitude of the heel-strike vibration of the landing foot, m
  double strike_vibration_hz = 25.0;       ///< its frequency, Hz
  double strike_vibration_decay_s = 0.03;  ///< its decay time constant, s
  double pelvis_height_m = 1.0;            ///< m
  /// Swing of each foot, in step lengths of pelvis travel; stance lasts 2 - swing_steps. Walking: 0.8 (stance 1.2:
  /// double support). Above 1 the gait runs: a stance shorter than half the stride, flight phases with no foot down.
  double swing_steps = 0.8;
};

/// Wheel encoders: systematic geometry errors (the true cart differs from its nominal geometry) and random slip.
struct EncoderModel {
  double rate_hz = 100.0;  ///< latch rate, Hz
  /// The first latch's instant after the session start, s (0 <= phase_s < 1/rate_hz): latches at phase + k/rate,
  /// each the wheels' angles at that exact instant (interpolated within the 1 ms simulation grid).
  double phase_s = 0.0;
  double left_diameter_error = -0.0015;     ///< true/nominal - 1, left wheel
  double right_diameter_error = -0.0005;    ///< true/nominal - 1, right wheel
  double separation_error = 0.005;          ///< true/nominal - 1, effective wheel separation
  double turn_slip_sd = 0.015;              ///< s.d. of the fractional heading error from scrubbing in a turn
  double turn_slip_corr_rad = 1.0;          ///< correlation of that error, in radians turned
  double roll_noise_m_per_sqrt_m = 0.0008;  ///< random per-wheel rolling error, m per sqrt(m) travelled
};

/// Yaw gyro: fiber-optic-like errors.
struct GyroModel {
  double rate_hz = 100.0;  ///< output rate, Hz
  /// Offset of the output instants, s (0 <= phase_s < 1/rate_hz): sample k (k >= 1) at phase + k/rate, integrating
  /// the period before it.
  double phase_s = 0.0;
  double bias_radps = 0.0005;                        ///< turn-on bias, rad/s (about 100 deg/h)
  double bias_sd_radps = 0.0002;                     ///< session-to-session s.d. of the turn-on bias, rad/s
  double bias_walk_radps_per_sqrt_s = 2.5e-5;        ///< bias random walk, rad/s/sqrt(s)
  double angle_random_walk_rad_per_sqrt_s = 2.0e-4;  ///< white rate noise as ARW, rad/sqrt(s)
  double scale_error = 0.004;                        ///< true output/true rate - 1
  double temperature_start_c = 25.0;                 ///< deg C
  double temperature_rise_c = 3.0;                   ///< warm-up rise, deg C
  double temperature_tau_s = 300.0;                  ///< warm-up time constant, s
  double bias_temp_coeff_radps_per_c = 5.0e-6;       ///< bias change per deg C, rad/s/C
};

/// Motion capture: noise, cart vibration, occlusion.
struct MocapModel {
  double rate_hz = 100.0;  ///< frame rate, Hz
  double phase_s = 0.0;    ///< the first frame's instant after the session start, s (0 <= phase_s < 1/rate_hz)
  /// More markers on the subject's body (trunk, thighs, shanks: bodyMarkerLabels()), after the scene's in every
  /// frame; their noise and dropouts come from their own random stream, so every other marker stays as it was.
  /// Not in GROUND_TRUTH.
  int extra_markers = 0;
  double still_noise_m = 0.024e-3;        ///< per-marker noise with the cart still, m (paper)
  double vibration_sd_m = 2.27e-3;        ///< cart vibration seen on every marker while moving, m s.d. (paper)
  double vibration_ref_speed_mps = 1.25;  ///< vibration scales with speed up to this, m/s
  double vibration_corr_s = 0.02;         ///< correlation time of the vibration, s
  double marker_dropout_per_s = 0.3;      ///< rate at which a single marker is lost, 1/s
  double marker_dropout_mean_s = 0.08;    ///< mean length of a single-marker dropout, s
  double foot_occlusion_per_s = 0.17;     ///< rate at which a whole foot is hidden, 1/s
  double foot_occlusion_mean_s = 0.10;    ///< mean length of a whole-foot occlusion, s
  double residual_m = 0.3e-3;             ///< typical reconstruction residual, m
};

/// Markers fixed in the world (`sim.scene:`): fiducials and stationary objects, placed where given and seen by the
/// mocap whenever they are inside the cameras' view. They follow the subject's labels in every frame (visible or
/// not), draw their noise and dropouts from their own random stream and shake with the same vibration.
struct SceneConfig {
  std::vector<FixedMarker> markers;  ///< true positions (sim.scene.markers_file: CSV label,x_m,y_m,z_m), world m
  MocapView view;                    ///< what the cameras see (sim.scene.view_*)
};

struct ScenarioConfig {
  std::string name = "rectangle_cw";    ///< rectangle_cw, rectangle_ccw, straight_<L>m, file
  std::string path_kind = "rectangle";  ///< straight | rectangle | file | still
  double straight_length_m = 20.0;      ///< for straight paths, m
  double rect_long_m = 36.0;            ///< rectangle sides, m (corridor grid 36 x 20 m: ~112 m loop)
  double rect_short_m = 20.0;
  double corner_radius_m = 1.0;  ///< m
  bool clockwise = true;
  std::vector<Eigen::Vector2d> waypoints;  ///< for path_kind == file, world m
  MotionConfig motion;
  GaitConfig gait;
  EncoderModel encoders;
  GyroModel gyro;
  MocapModel mocap;
  SceneConfig scene;
  /// The simulated cart's nominal geometry (sim.cart); the truth is this times (1 + encoders.*_error). Independent
  /// of the geometry the estimator is given (EstimatorConfig::wheels, `cart:`), so a calibration can be checked.
  WheelGeometry nominal;
  double truth_rate_hz = 100.0;  ///< ground-truth publication rate, Hz
  /// Laps of a closed path (rectangle, closed file path): the cart drives round this many times before stopping
  /// (93 s a lap on the default rectangle: 39 laps make an hour). 1 for an open path.
  int laps = 1;
};

/// A named scenario with protocol defaults: "rectangle_cw", "rectangle_ccw", "straight_<L>m" (e.g. straight_20m),
/// "shuttle" (forward 10 m, back 5 m), "running_<L>m" (straight, the subject running ahead of a cart pushed at
/// running speed: runningGait()). Throws std::invalid_argument for an unknown name.
/// Also mocart-calibrate's sessions: "square_<L>m_cw" / "square_<L>m_ccw" (an L x L square, UMBmark) and
/// "still_<T>s" (path_kind "still": the cart stands still for T s, for the gyro's Allan deviation).
ScenarioConfig namedScenario(const std::string& name);
/// The calibration names above into c (true), or false for another name; std::invalid_argument for a bad number.
bool parseCalibrationScenario(const std::string& name, ScenarioConfig& c);

/// The running_<L>m scenarios' gait and motion: a treadmill-like runner at 3.6 m/s, 1.3 m steps, a stance of 0.7
/// step lengths of travel (35 % of the stride, about 0.25 s) and a flight of 0.3 (about 0.11 s) per step.
void runningGait(ScenarioConfig& c);

struct TruthSample {
  int64_t time_us = 0;
  int64_t seq = 0;
  double x_m = 0, y_m = 0, yaw_rad = 0, speed_mps = 0, yaw_rate_radps = 0, distance_m = 0;
  int8_t stance = 0;            ///< 0 none, 1 left, 2 right, 3 both
  std::vector<Marker> markers;  ///< world frame, exact
};

/// One of the simulated subject's footfalls (a step k of the gait model with a contact inside the session): exact,
/// from the model itself (read-only: the gait's own placements and contact times, not a detector).
struct TrueFootfall {
  int side = 0;                    ///< 1 left, 2 right (mocart::Foot)
  double contact_s = 0.0;          ///< heel strike: the instant the foot lands, s since the session start
  double lift_s = -1.0;            ///< toe-off: when it leaves the floor again, s since the start; -1 if it never does
  Eigen::Vector2d heel_m;          ///< the heel marker where the foot stands once planted (after its slip), world m
  Eigen::Vector2d contact_heel_m;  ///< the heel marker at the contact (before the slip), world m
};

class Scenario {
 public:
  /// start_us: the session start (world-frame instant) in us since the epoch.
  Scenario(ScenarioConfig cfg, uint64_t seed, int64_t start_us);

  double duration_s() const;
  const ScenarioConfig& config() const { return cfg_; }
  const Path& path() const { return path_; }
  uint64_t seed() const { return seed_; }
  int64_t start_us() const { return start_us_; }

  std::vector<EncoderSample> encoders() const;
  std::vector<GyroSample> gyro() const;
  std::vector<MocapFrame> mocap() const;
  std::vector<TruthSample> truth() const;

  /// The same samples one at a time, for sessions too long to hold (an hour of 50 markers at 200 Hz): the vectors
  /// above are these streams collected. Each holds a reference to its Scenario, which must outlive it.
  class EncoderStream {
   public:
    explicit EncoderStream(const Scenario& sc);
    bool next(EncoderSample& out);  ///< false at the end

   private:
    const Scenario& sc_;
    Rng rng_;
    double dl_true_, dr_true_, b_true_, cpr_;
    double ang_l_ = 0, ang_r_ = 0, prev_l_ = 0, prev_r_ = 0, slip_;
    size_t i_ = 0;
    bool grid_done_ = false;  ///< grid point i_ integrated
    int64_t k_ = 0;
    double next_t_;
  };
  class GyroStream {
   public:
    explicit GyroStream(const Scenario& sc);
    bool next(GyroSample& out);

   private:
    const Scenario& sc_;
    Rng rng_;
    double b0_, walk_ = 0.0;
    int64_t k_ = 1;
  };
  class MocapStream {
   public:
    explicit MocapStream(const Scenario& sc);
    bool next(MocapFrame& out);  ///< reuses out's markers (no allocation once sized)

   private:
    const Scenario& sc_;
    Rng rng_, scene_rng_, body_rng_;
    std::vector<bool> marker_lost_, scene_lost_, body_lost_;
    bool foot_hidden_[2] = {false, false};
    Eigen::Vector3d vib_ = Eigen::Vector3d::Zero();
    double dt_, a_;
    int64_t k_ = 0;
    std::vector<Eigen::Vector3d> body_;
  };
  class TruthStream {
   public:
    explicit TruthStream(const Scenario& sc) : sc_(sc) {}
    bool next(TruthSample& out);

   private:
    const Scenario& sc_;
    int64_t k_ = 0;
  };
  /// The subject's footfalls in time order: every step whose contact happens within the session (the two feet
  /// standing at the start have none). For gait metrics' truth (analysis/gait.hpp).
  std::vector<TrueFootfall> footfalls() const;
  /// Marker labels in stream order.
  static const std::vector<std::string>& markerLabels();
  /// The labels of the first n extra body markers (MocapModel::extra_markers): BODY_01, BODY_02, ...
  static std::vector<std::string> bodyMarkerLabels(int n);

 private:
  struct State {
    double t, s, v, x, y, yaw, yaw_rate;
  };
  void planMotion();
  State stateAt(double t) const;  // interpolated on the grid
  std::vector<Eigen::Vector3d> markersWorld(double t, int8_t* stance) const;
  /// The extra body markers at t, world frame, from the subject's markers at t (markersWorld).
  void bodyMarkersWorld(const std::vector<Eigen::Vector3d>& subject, double pelvis_yaw,
                        std::vector<Eigen::Vector3d>& out) const;
  /// The path driven `laps` times (the plain path when laps is 1): arc length over all laps, yaw unwrapped.
  PathPoint pathAt(double s) const;
  double maxAbsCurvature(double s0, double s1) const;
  double tickTime(int64_t k, double rate) const { return static_cast<double>(k) / rate; }
  int64_t toUs(double t) const { return start_us_ + static_cast<int64_t>(std::llround(t * 1e6)); }

  ScenarioConfig cfg_;
  uint64_t seed_;
  int64_t start_us_;
  Path path_;
  double grid_dt_ = 0.001;
  std::vector<State> grid_;
  // Gait: placement arc length, slip and contact time for each step k (even left, odd right).
  std::vector<double> place_s_, slip_, contact_t_;
  std::vector<std::string> body_labels_;  ///< bodyMarkerLabels(mocap.extra_markers)
};

}  // namespace mocart::sim
