// mocart-calibrate's plot: the gyro's Allan deviation on log-log axes with its fitted lines (mocart/analysis/
// calibration.hpp).
#pragma once

#include "mocart/analysis/calibration.hpp"

#include <string>

namespace mocart::tools::calibrate {

/// Log-log PNG with the fitted lines. Throws std::runtime_error if it cannot be written.
void allanPlot(const AllanFit& f, const std::string& png_path);

}  // namespace mocart::tools::calibrate
