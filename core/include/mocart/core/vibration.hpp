// The cameras' common-mode shake (docs/vibration_removal.md): the cart's camera frame shakes as one rigid body, so
// the fast part of every marker's cart-frame motion is common. Markers known to stand still in the world (the
// survey's fiducials and estimator.vibration.stationary_labels: the references) show it: placed in the world with
// the cart pose, a reference's position should be still; what moves faster than the pose error can is the shake.
// Live: a causal estimate per frame (VibrationEstimator). Offline: a two-sided one over the whole session
// (estimateVibrationTwoSided). Both give the shake in the cart frame (observed minus still); removeVibration takes
// it out of a frame's markers.
// Pure: no bus, no files, no clock.
#pragma once

#include "mocart/core/fixed_markers.hpp"
#include "mocart/core/marker_labels.hpp"
#include "mocart/core/samples.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace mocart {

/// One frame's shake estimate (mocart.vibration_t).
struct VibrationEstimate {
  int64_t time_us = 0;                                 ///< the mocap frame's instant, us
  int64_t frame_number = 0;                            ///< the mocap frame's number
  Method method{};                                     ///< whose pose placed the references in the world
  int references = 0;                                  ///< references in view that were used (warmed up)
  bool valid = false;                                  ///< at least min_references used
  bool applied = false;                                ///< removed from the frame (estimator.vibration.enabled)
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  ///< cart frame, observed minus still, m; 0 if not valid
};

/// Which markers of a mocap stream are references (marker_labels.hpp: resolved once per layout).
class ReferenceMarkers : public MarkerLabels {
 public:
  ReferenceMarkers() = default;
  /// Every fiducial's label and every stationary label (a label listed in both counts once).
  ReferenceMarkers(const VibrationConfig& v, const FiducialConfig& f);
};

/// Per-reference fit of its world position over time: an exponentially weighted (time constant tau) least-squares
/// line, so a steady drift of the reference's world position (the pose's error growing) is followed without lag and
/// is not taken for shake.
struct DriftFit {
  double s0 = 0, s1 = 0, s2 = 0;  // sum of w, w*u, w*u^2 (u: time relative to the fit's current instant, s)
  Eigen::Vector3d sx = Eigen::Vector3d::Zero(), sux = Eigen::Vector3d::Zero();  // sum of w*x, w*u*x
  /// Moves the fit's instant by dt_s (> 0) and decays the weights by exp(-dt_s / tau_s).
  void advance(double dt_s, double tau_s);
  void add(const Eigen::Vector3d& x) { s0 += 1, sx += x; }  // at the fit's instant (u = 0)
  void merge(const DriftFit& o);
  /// The line's value at the fit's instant. The slope is held back by ridge_s2 (a prior on it: as if the samples
  /// spread that much more, s^2), so samples spanning a short time give about their weighted mean.
  Eigen::Vector3d value(double ridge_s2) const;
};

/// The live (causal) estimate: one call per mocap frame, in time order, with a cart pose at the frame's instant
/// whose error grows slowly and never jumps (the estimator gives the gyro method's once valid, before that the
/// markers method's: docs/vibration_removal.md). A reference is used from warmupSeconds() after it came into view (its
/// fit needs that much history); a reference unseen for longer than highpass_s starts over. The estimate is the mean of
/// the used references' shake (world position minus their fit), rotated into the cart frame.
class VibrationEstimator {
 public:
  explicit VibrationEstimator(const VibrationConfig& v = {}, const FiducialConfig& f = {});
  bool configured() const { return refs_.any(); }
  /// Nullopt when no reference is in view (nothing to report); otherwise the estimate (valid or not). The frame is
  /// not changed; the pose must be valid (otherwise the references' state is left as it is and nullopt returned).
  std::optional<VibrationEstimate> update(const MocapFrame& f, const CartPose& pose);
  /// Forget every reference's history (after a resume, or a jump in the pose).
  void reset();
  double warmupSeconds() const;

 private:
  VibrationConfig cfg_;
  ReferenceMarkers refs_;
  struct Ref {
    DriftFit fit;
    int64_t first_us = 0, last_us = 0;
    bool seen = false;
  };
  std::vector<Ref> state_;
};

/// One mocap frame as the offline estimate needs it: the references in view, placed in the world.
struct ReferenceSighting {
  int reference = 0;        ///< its number (ReferenceMarkers::labels())
  Eigen::Vector3d world_m;  ///< world position with the frame's pose, m
};
struct VibrationFrame {
  int64_t time_us = 0;
  int64_t frame_number = 0;
  Method method{};
  double yaw_rad = 0.0;  ///< the pose's heading (to rotate the estimate into the cart frame)
  bool posed = false;    ///< the frame had a valid pose (otherwise no estimate)
  std::vector<ReferenceSighting> sightings;
};

/// The references of f placed in the world with pose (an entry of the offline estimate's input).
VibrationFrame sightReferences(const MocapFrame& f, const CartPose& pose, ReferenceMarkers& refs);

/// The offline (two-sided) estimate over a whole session's frames (time order): per reference, its fit from both
/// sides of each instant (the same exponential weights forward and backward in time: zero phase, no lag), so an
/// estimate is valid at a reference's first sight too. One result per frame with a reference in view (frames without
/// one get none); applied is left false.
std::vector<VibrationEstimate> estimateVibrationTwoSided(const std::vector<VibrationFrame>& frames,
                                                         const VibrationConfig& v, size_t num_references);

/// Subtracts offset_cart from every visible marker's cart-frame position.
void removeVibration(MocapFrame& f, const Eigen::Vector3d& offset_cart);

}  // namespace mocart
