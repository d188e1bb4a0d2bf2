// The figures of wheel and gyro odometry on a real robot's run against its reference trajectory (the real-data
// section, mocart/tools/real_odom.hpp): the paper's odom and gyro methods (Eq. 3-5) with the robot's nominal
// geometry and after the reference fit (mocart/analysis/calibration.hpp), end errors against the reference, and the
// fitted parameters.
#pragma once

#include "mocart/analysis/calibration.hpp"
#include "mocart/analysis/real_data.hpp"

#include <string>

namespace mocart::tools::real_odom {

/// What the figures' notes say of the run: the reference's name, where the nominal geometry comes from, and how the
/// calibration was made (in-sample when the fit is made on the same run).
struct Notes {
  std::string reference, nominal, calibrated;
};
/// Figures of dataset: "end error, nominal" / "end error, calibrated" (% of the reference's path) and "heading error
/// at the end, ..." (deg, signed) for methods odom and gyro, and the fitted parameters (method mocart-calibrate).
/// s: the run with its reference (GROUND_TRUTH), fit: the reference fit of s from nominal.
void odometryFigures(real_data::Section& sec, const std::string& dataset, const calibrate::Session& s,
                     const WheelGeometry& nominal, const calibrate::ReferenceFit& fit, const Notes& notes);

}  // namespace mocart::tools::real_odom
