// The report's real-data section for wheel and gyro odometry: the MBot 2017 square (shared/data/mbot2017, OptiTrack)
// imported with mocart-import's logic, the paper's odom and gyro methods (Eq. 3-5) with the robot's nominal geometry
// and after mocart-calibrate's reference fit (tick scale per wheel, wheelbase, gyro scale from OptiTrack's
// increments, or its whole-run totals), end errors against OptiTrack. The fit is made on the same run (the only MBot
// log with a reference here): the section says so (in-sample). No split-half figure: mid-run, OptiTrack's stamps are
// not consistently aligned with the robot's (docs/real_data.md).
#pragma once

#include "mocart/analysis/real_data.hpp"

#include <string>

namespace mocart::tools::real_odom {

/// The MBot log's path under data_dir.
inline constexpr const char* kMbotSquare = "mbot2017/sweep_drive_square_10mx10m_5cm.log";

/// Figures (dataset = kMbotSquare): "end error, nominal" / "end error, calibrated" (% of OptiTrack's path) and
/// "heading error at the end, ..." (deg, signed) for methods odom and gyro, and the fitted parameters (method
/// mocart-calibrate). A missing or unreadable file is a skipped line.
real_data::Section odometryOnRealRobots(const std::string& data_dir);

}  // namespace mocart::tools::real_odom
