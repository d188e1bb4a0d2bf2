// Foot-referenced ("leap-frog") localization: paper Eq. 1-2, raw and Kalman-filtered.
// The stance foot is still on the ground, so its markers' motion in the cart frame is minus the cart's motion.
// Valid on straight paths: the result is a distance along the cart's x axis.
#pragma once

#include "mocart/core/kalman.hpp"
#include "mocart/core/marker_labels.hpp"
#include "mocart/core/samples.hpp"
#include "mocart/core/state_bytes.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace mocart {

struct FootConfig {
  std::vector<std::string> left_markers{"L_HEEL", "L_INSTEP", "L_TOE"};   ///< labels on the left foot
  std::vector<std::string> right_markers{"R_HEEL", "R_INSTEP", "R_TOE"};  ///< labels on the right foot
  double stance_max_height_m =
      0.05;                        ///< a foot whose lowest marker is higher than this (above the floor) is in swing, m
  double switch_margin_m = 0.002;  ///< the other foot must be lower by this much to become the stance foot, m
  double double_support_dz_m = 0.004;  ///< both feet grounded and within this height: both are used (KF only), m
  double max_frame_gap_s = 0.25;       ///< a longer gap between frames restarts differencing, s
  double occlusion_hold_s = 0.4;       ///< an occluded stance foot stays the stance foot this long, s
  int max_consecutive_rejects = 15;    ///< after this many gated measurements in a row the filter re-acquires
  int trust_after_accepted = 50;       ///< accepted measurements before the filter may overrule the stance choice
  // A foot's speed is a measurement only while the foot is planted: grounded, past the landing transient, flat
  // (its markers move together) and not lifting. Otherwise the filter holds its speed (swing, flight, early stance).
  /// Early stance: a foot that has just landed is not yet planted (heel-strike transient, the landing foot still
  /// sliding). Its speed is not measured for this long after it became grounded, s ...
  double settle_s = 0.30;
  /// ... or for this fraction of the foot's previous stance, if shorter (a running stance is short).
  double settle_stance_fraction = 0.5;
  /// A foot that lands after a flight phase (the other foot lifted off before it touched down: running) takes the
  /// body's whole weight at once: its landing (impact, loading to foot flat) is over within about the first third of
  /// the stance. It is settled after this fraction of its previous stance (or settle_s if shorter); a walking foot,
  /// loaded gradually through double support, keeps settle_stance_fraction.
  double flight_settle_stance_fraction = 0.3;
  /// A rolling foot (heel strike, heel rise) is not flat on the floor: the spread of its markers' velocities (the
  /// largest 3-D difference from the contact marker's), times this, is added (in quadrature) to the measurement s.d.
  /// (dimensionless) ...
  double roll_sd_gain = 1.0;
  /// ... and a spread above roll_max_spread_mps or roll_max_spread_speed_fraction times the foot's speed (the
  /// cart's speed it measures), whichever is larger, is no measurement. The foot turns through about the same angles
  /// in every stance, in a time that shortens as the gait speeds up, so its markers' spread grows with the speed:
  /// the fixed floor covers slow walking, the fraction running, m/s and dimensionless.
  double roll_max_spread_mps = 0.15;
  double roll_max_spread_speed_fraction = 0.1;
  /// A foot whose lowest marker is this far above where that foot stands (its planted height) is lifting off, m.
  double lift_margin_m = 0.01;
  /// The filter starts on this many successive stance-foot measurements that agree (no standstill needed).
  int init_measurements = 6;
  double init_spread_mps = 0.25;  ///< they agree when their s.d. is below this, m/s
  SpeedKalmanConfig kalman;
};

enum class Foot : int8_t { kNone = 0, kLeft = 1, kRight = 2 };

/// Per-frame outcome, for diagnostics and tests.
struct FootStep {
  Foot stance = Foot::kNone;
  bool measured = false;  ///< a stance-foot displacement was available this frame
  double raw_speed_mps = kNaN;
  /// The stance foot is planted (grounded, past the early-stance transient): raw_speed_mps is a trustworthy
  /// measurement of the cart's speed with s.d. meas_sd_mps. False in flight, swing, early stance or occlusion.
  bool planted = false;
  double meas_sd_mps = kNaN;  ///< s.d. of raw_speed_mps as a speed measurement when planted, m/s
  /// Stance phases: the foot that became grounded (its lowest marker came down below stance_max_height_m: a heel
  /// strike) or left the floor (toe-off) in this frame; kNone if none did. Not reported for the first frame.
  Foot touch_down = Foot::kNone;
  Foot lift_off = Foot::kNone;
};

/// One frame of the smoothed (whole-recording) speed filter.
struct FootSmoothedStep {
  int64_t time_us = 0;
  double distance_m = 0.0, speed_mps = 0.0;
  double distance_var_m2 = 0.0;
};

struct FootCounters {
  int64_t frames = 0;
  int64_t frames_without_stance = 0;  ///< no visible stance-foot marker pair: Eq. 1 has no measurement
  int64_t gated = 0;                  ///< KF measurements rejected by the innovation gate
  int64_t reacquired = 0;             ///< KF re-acquisitions after a run of rejections
  int64_t stance_corrected = 0;       ///< stance foot switched because only the other foot agreed with the KF
  int64_t frame_gaps = 0;             ///< gaps longer than max_frame_gap_s
  int64_t not_planted = 0;            ///< stance-foot measurements left out: not planted (landing, rolling, lifting)
  int64_t history_overflow = 0;       ///< frames not recorded for the smoother (history full)
};

class FootReferenced {
 public:
  explicit FootReferenced(FootConfig c);
  /// Process one mocap frame (cart frame): stance choice, Eq. 1-2 (raw) and the filter step. Returns the frame's
  /// stance foot and raw measurement; filteredPose() and rawPose() give the poses after it.
  FootStep update(const MocapFrame& f);
  CartPose filteredPose() const;
  CartPose rawPose() const;
  const FootCounters& counters() const { return counters_; }
  /// The stance foot chosen in the last frame (kNone before the first, or while neither foot is grounded and seen).
  Foot stance() const { return stance_; }
  bool started() const { return prev_.has_value(); }
  /// The filter has started (a standstill or the first consistent stance-foot measurements). Before, its distance is
  /// the raw one; at the start it becomes the start speed times the time since the first frame.
  bool filterStarted() const { return filter_started_; }
  /// Keep every frame's filter step (prior, posterior) for smoothed(), at most max_steps frames (offline use).
  void recordHistory(size_t max_steps) { history_max_ = max_steps; }
  /// Rauch-Tung-Striebel over the recorded history: each frame's distance and speed from every measurement before
  /// and after it. Empty if nothing was recorded or the history overflowed.
  std::vector<FootSmoothedStep> smoothed() const;
  /// Resumable state: the filter's (distance, speed) and covariance, the raw distance, the stance tracking and the
  /// last frame, not the smoother history. The first frame after a restore is a frame gap (max_frame_gap_s): the
  /// filter predicts across it with its speed and differencing restarts.
  void save(StateWriter& w) const;
  bool restore(StateReader& r);

 private:
  /// One foot in one frame (cart frame).
  struct FootObservation {
    double lowest_z_m = kNaN;                // height of its lowest visible marker above the floor, m
    std::vector<Eigen::Vector3d> markers_m;  // one per configured label, NaN where not visible, m
  };
  /// Both feet in one frame.
  struct FeetObservation {
    int64_t time_us = 0;
    FootObservation left, right;
    const FootObservation& of(Foot foot) const { return foot == Foot::kLeft ? left : right; }
  };
  /// Which feet are on the floor in this frame (lowest marker seen and below stance_max_height_m).
  struct Support {
    double left_z_m = kNaN, right_z_m = kNaN;  // each foot's lowest marker height, m (NaN: foot not seen)
    bool left_grounded = false, right_grounded = false;
    bool grounded(Foot foot) const {
      return foot == Foot::kLeft ? left_grounded : foot == Foot::kRight ? right_grounded : false;
    }
    bool seen(Foot foot) const {
      return std::isfinite(foot == Foot::kLeft ? left_z_m : foot == Foot::kRight ? right_z_m : kNaN);
    }
  };
  /// One foot's markers over the last frame interval.
  struct FootMotion {
    double cart_speed_mps = kNaN;  // minus the forward speed of the marker nearest the floor (Eq. 1), m/s
    double spread_mps = 0.0;       // largest |velocity - contact marker's velocity| of its markers (3-D), m/s
  };
  /// Eq. 1 over the last frame interval: the cart's forward speed measured by each foot, m/s.
  struct CartSpeedMeasurements {
    std::optional<double> from_stance_mps;             // only from a grounded stance foot
    std::optional<double> from_other_mps;              // from the other foot, grounded or not
    double stance_sd_mps = kNaN, other_sd_mps = kNaN;  // their s.d. as measurements (NaN: not planted), m/s
    bool other_grounded = false;
    bool double_support = false;  // both feet grounded within double_support_dz_m of each other
  };

  /// The foot's configured markers in f (labels resolves them once per layout).
  static FootObservation observe(const MocapFrame& f, MarkerLabels& labels);
  /// Forward velocity (m/s, cart frame) of the foot's marker nearest the floor among those seen in both frames.
  static std::optional<FootMotion> footMotion(const FootObservation& prev, const FootObservation& cur, double dt_s);
  /// Tracks when each foot became grounded (its stance age) and how long its stances last.
  void trackContacts(const Support& s, int64_t time_us, bool first, FootStep* step);
  /// Grounded, settled and flat (everything of planted but the lift check).
  bool settledFlat(Foot foot, const Support& s, const FootMotion& m, int64_t time_us) const;
  /// The foot's current stance began after a flight phase: the other foot had lifted off before it touched down and
  /// is still in the air.
  bool landedFromFlight(Foot foot) const;
  /// Follows each settled, flat foot's planted height.
  void trackFloors(const FeetObservation& cur, const Support& s, double dt_s);
  /// Measurement s.d. of a foot's speed, NaN if the foot is not planted (not grounded or in early stance).
  double plantedSd(Foot foot, const Support& s, const FootMotion& m, int64_t time_us) const;
  /// Starts the filter on the first consistent planted measurements.
  void tryStartFilter(const CartSpeedMeasurements& m);
  void record(double dt_s, const Eigen::Vector2d& x_prior, const Eigen::Matrix2d& P_prior);
  Support support(const FeetObservation& feet) const;
  /// The stance foot by height, with hysteresis and an occlusion hold; updates stance_.
  void chooseStance(const Support& s, int64_t time_us);
  CartSpeedMeasurements measureCartSpeed(const FeetObservation& cur, const Support& s, double dt_s) const;
  /// Eq. 2, the raw (leap-frog) method: the distance is the sum of stance-foot displacements.
  void leapFrogStep(const CartSpeedMeasurements& m, double dt_s, FootStep& step);
  /// The Kalman filter over one frame interval: predict, update with the feet, re-acquire when lost.
  void filterStep(const CartSpeedMeasurements& m, double dt_s);
  /// The measurement updates; true if any foot's measurement passed the gate. May correct the stance foot.
  bool updateFilterWithFeet(const CartSpeedMeasurements& m);
  /// Counts a frame whose measurements the gate all rejected; after a run of them, resets the speed.
  void trackRejections(const CartSpeedMeasurements& m, bool accepted);
  void advance(const FeetObservation& cur);

  FootConfig cfg_;
  MarkerLabels left_labels_, right_labels_;  // cfg_'s foot markers, resolved once per stream layout
  SpeedKalman kf_;
  std::optional<FeetObservation> prev_;
  Foot stance_ = Foot::kNone;
  double raw_distance_m_ = 0.0;
  double raw_speed_mps_ = 0.0;
  int64_t time_us_ = 0;
  int64_t first_time_us_ = 0;
  int consecutive_rejects_ = 0;
  int64_t accepted_total_ = 0;
  int64_t stance_seen_us_ = 0;             // last frame in which the stance foot was visible
  int64_t contact_us_[2] = {0, 0};         // when each foot (left, right) last became grounded
  bool was_grounded_[2] = {false, false};  // each foot's grounded state when last seen
  double stance_s_[2] = {kNaN, kNaN};      // each foot's last stance duration, s
  double floor_z_[2] = {kNaN, kNaN};       // each foot's planted height (lowest marker, averaged), m
  bool filter_started_ = false;
  std::vector<double> init_speeds_;  // planted measurements awaiting the filter's start, m/s
  Foot init_foot_ = Foot::kNone;     // the foot that made them
  struct HistoryStep {
    int64_t time_us;
    double dt_s;
    Eigen::Vector2d x_prior, x_post;
    Eigen::Matrix2d P_prior, P_post;
  };
  size_t history_max_ = 0;
  std::vector<HistoryStep> history_;
  FootCounters counters_;
};

}  // namespace mocart
