// World-frame markers placed with a whole-session (smoothed) pose track: mocart-offline's second pass over a log
// writes them on MARKERS_WORLD_SMOOTHED (docs/fused.md).
#pragma once

#include "mocart/core/estimator.hpp"

#include <optional>
#include <vector>

namespace mocart {

/// The pose at t_us, linearly interpolated between the valid poses around it (time-sorted); nullopt before the
/// first or after the last valid pose. Covariance, speed and rates are the earlier pose's.
std::optional<CartPose> interpolatePose(const std::vector<CartPose>& poses, int64_t t_us);

/// A frame's markers in the world frame with the given cart pose; markers not visible, non-finite or further than
/// max_marker_range_m from the cart are marked not visible (as the estimator does for MARKERS_WORLD).
WorldMarkers placeMarkers(const MocapFrame& f, const CartPose& cart, double max_marker_range_m);
/// The same into a WorldMarkers kept by the caller (its markers and labels keep their capacity: mocart-offline's
/// second pass places every frame without allocating).
void placeMarkers(const MocapFrame& f, const CartPose& cart, double max_marker_range_m, WorldMarkers& out);

}  // namespace mocart
