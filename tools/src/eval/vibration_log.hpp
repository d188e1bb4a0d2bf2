// The vibration of a recorded session: its world-frame markers and removed shake read from the log, measured
// (mocart/analysis/vibration_measurement.hpp) and its spectrum drawn (mocart/reporting/plots.hpp).
#pragma once

#include "mocart/analysis/vibration_measurement.hpp"

#include <string>

namespace mocart::eval::vibration {

/// Reads a log's MARKERS_WORLD(_SMOOTHED) and VIBRATION(_SMOOTHED) and measures every column present. nullopt-like:
/// markers empty when no stationary marker is in the log. With report_dir, draws the spectrum figure there.
SessionVibration analyseLog(const std::string& path, const Options& opt, const std::string& report_dir);

}  // namespace mocart::eval::vibration
