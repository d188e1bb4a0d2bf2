// Foot-referenced ("leap-frog") localization: paper Eq. 1-2, raw and Kalman-filtered.
// The stance foot is still on the ground, so its markers' motion in the cart frame is minus the cart's motion.
// Valid on straight paths: the result is a distance along the cart's x axis.
#pragma once

#include "mocart/core/kalman.hpp"
#include "mocart/core/samples.hpp"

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
  SpeedKalmanConfig kalman;
};

enum class Foot : int8_t { kNone = 0, kLeft = 1, kRight = 2 };

/// Per-frame outcome, for diagnostics and tests.
struct FootStep {
  Foot stance = Foot::kNone;
  bool measured = false;  ///< a stance-foot displacement was available this frame
  double raw_speed_mps = kNaN;
};

struct FootCounters {
  int64_t frames = 0;
  int64_t frames_without_stance = 0;  ///< no visible stance-foot marker pair: Eq. 1 has no measurement
  int64_t gated = 0;                  ///< KF measurements rejected by the innovation gate
  int64_t reacquired = 0;             ///< KF re-acquisitions after a run of rejections
  int64_t stance_corrected = 0;       ///< stance foot switched because only the other foot agreed with the KF
  int64_t frame_gaps = 0;             ///< gaps longer than max_frame_gap_s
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
  bool started() const { return prev_.has_value(); }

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
  /// Eq. 1 over the last frame interval: the cart's forward speed measured by each foot, m/s.
  struct CartSpeedMeasurements {
    std::optional<double> from_stance_mps;  // only from a grounded stance foot
    std::optional<double> from_other_mps;   // from the other foot, grounded or not
    bool other_grounded = false;
    bool double_support = false;  // both feet grounded within double_support_dz_m of each other
  };

  FootObservation observe(const MocapFrame& f, const std::vector<std::string>& labels) const;
  /// Forward velocity (m/s, cart frame) of the foot's marker nearest the floor among those seen in both frames.
  static std::optional<double> contactMarkerVelocity(const FootObservation& prev, const FootObservation& cur,
                                                     double dt_s);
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
  SpeedKalman kf_;
  std::optional<FeetObservation> prev_;
  Foot stance_ = Foot::kNone;
  double raw_distance_m_ = 0.0;
  double raw_speed_mps_ = 0.0;
  int64_t time_us_ = 0;
  int consecutive_rejects_ = 0;
  int64_t accepted_total_ = 0;
  int64_t stance_seen_us_ = 0;  // last frame in which the stance foot was visible
  FootCounters counters_;
};

}  // namespace mocart
