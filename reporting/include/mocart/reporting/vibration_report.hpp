// The vibration section of the report (docs/vibration.md): the table per session and column, the text lines and
// summary.json's array, from the measurement (mocart/analysis/vibration_measurement.hpp).
#pragma once

#include "mocart/analysis/vibration_measurement.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace mocart::eval::vibration {

/// The report section (markdown) of every session with stationary markers; "" if none.
std::string markdown(const std::vector<SessionVibration>& sessions);
/// One line per session and column (mocart-eval's stdout); "" if none.
std::string text(const std::vector<SessionVibration>& sessions);
/// summary.json's "vibration" array.
nlohmann::json json(const std::vector<SessionVibration>& sessions);

}  // namespace mocart::eval::vibration
