// PNG plots drawn with OpenCV: trajectories against ground truth, return-error clouds with 2-sigma ellipses,
// straight-walk distance error over time.
#pragma once

#include "mocart/analysis/evaluation.hpp"
#include "mocart/analysis/gait.hpp"
#include "mocart/analysis/signal.hpp"

#include <string>
#include <utility>
#include <vector>

namespace mocart::eval {

/// World-frame trajectories of every method against ground truth.
void plotTrajectory(const SessionData& d, const std::string& png, const std::string& title);
/// Distance error (estimate - truth) over time for each method (straight walks).
void plotDistanceError(const SessionData& d, const std::string& png, const std::string& title);
/// Return-position errors of the closed loops, per method and direction, with 2-sigma ellipses (paper's figure).
void plotReturnErrors(const std::vector<SessionResult>& results, const std::string& png);

/// A stride metric (member) of each stride against the distance walked at its start, left and right, the
/// simulation's truth as a thin black line when given (the gait section: stride length and speed vs distance walked).
void plotGaitVsDistance(const std::vector<gait::Stride>& strides, const std::vector<gait::Stride>& truth,
                        double gait::Stride::*member, const std::string& ylabel, const std::string& png,
                        const std::string& title);

/// A named polyline in data units (plotSeries).
struct PlotSeries {
  std::string name;
  Rgb colour;
  std::vector<std::pair<double, double>> points;
  int thickness = 2;
};
/// Polylines on one chart with a legend; equal_aspect for maps (x and y in the same unit).
void plotSeries(const std::vector<PlotSeries>& series, const std::string& png, const std::string& title,
                const std::string& xlabel, const std::string& ylabel, bool equal_aspect, int width = 1000,
                int height = 700);
/// Power spectral densities (m^2/Hz, drawn as log10 of mm^2/Hz) against frequency, one named curve each, the
/// high-pass cut-off as a vertical line (the vibration section, docs/vibration.md).
void plotSpectra(const std::vector<std::pair<std::string, const signal::Spectrum*>>& curves, double cutoff_hz,
                 const std::string& png, const std::string& title);

}  // namespace mocart::eval
