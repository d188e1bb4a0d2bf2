// PNG plots drawn with OpenCV: trajectories against ground truth, return-error clouds with 2-sigma ellipses,
// straight-walk distance error over time.
#pragma once

#include "evaluation.hpp"

#include <string>
#include <vector>

namespace mocart::eval {

/// World-frame trajectories of every method against ground truth.
void plotTrajectory(const SessionData& d, const std::string& png, const std::string& title);
/// Distance error (estimate - truth) over time for each method (straight walks).
void plotDistanceError(const SessionData& d, const std::string& png, const std::string& title);
/// Return-position errors of the closed loops, per method and direction, with 2-sigma ellipses (paper's figure).
void plotReturnErrors(const std::vector<SessionResult>& results, const std::string& png);

}  // namespace mocart::eval
