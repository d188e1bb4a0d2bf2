#include "mocart/tools/real_odom.hpp"

#include "mocart/analysis/real_odom.hpp"
#include "mocart/io/import.hpp"
#include "mocart/logio.hpp"
#include "mocart/tools/calibrate.hpp"

#include <unistd.h>

#include <filesystem>
#include <stdexcept>

namespace mocart::tools::real_odom {

namespace cal = mocart::tools::calibrate;

namespace {

/// The MBot log imported with mocart-import's logic (into a temporary log) and read as a calibration session.
cal::Session importedSession(const std::string& in) {
  const std::string tmp =
      (std::filesystem::temp_directory_path() / ("mocart_real_odom_" + std::to_string(::getpid()) + ".lcmlog"))
          .string();
  try {
    {
      LogReader reader(in);
      LogWriter writer(tmp);
      import::Options opt;
      import::run(reader, writer, import::mbot2017(), opt);
    }
    cal::Session s = cal::readSession(tmp);
    std::filesystem::remove(tmp);
    return s;
  } catch (...) {
    std::filesystem::remove(tmp);
    throw;
  }
}

}  // namespace

real_data::Section odometryOnRealRobots(const std::string& data_dir) {
  real_data::Section sec;
  sec.title = "Wheel and gyro odometry on a real robot (MBot 2017 square, OptiTrack), nominal and calibrated";
  const std::string mae = "maebot2016/convex_tsnowak.log";
  sec.skipped.push_back(mae + (std::filesystem::exists(data_dir + "/" + mae)
                                   ? ": no reference trajectory in the log (no OptiTrack): nothing to score against"
                                   : ": absent"));
  const std::string rel = kMbotSquare;
  const std::string in = data_dir + "/" + rel;
  if (!std::filesystem::exists(in)) {
    sec.skipped.push_back(rel + ": absent (" + in + ")");
    return sec;
  }
  cal::Session s;
  try {
    s = importedSession(in);
  } catch (const std::exception& e) {
    sec.skipped.push_back(rel + ": unreadable (" + e.what() + ")");
    return sec;
  }
  if (s.truth.size() < 10) {
    sec.skipped.push_back(rel + ": no OptiTrack TRUE_POSE in the log");
    return sec;
  }
  const WheelGeometry nominal = import::mbot2017().geometry;
  odometryFigures(sec, rel, s, nominal, cal::fitReference({s}, nominal),
                  {"OptiTrack", "MANIFEST geometry",
                   "in-sample: mocart-calibrate --reference on this same run (the only MBot log with OptiTrack here)"});
  // No held-out check inside this run: mid-run, OptiTrack's stamps are not consistently aligned with the robot's
  // (docs/real_data.md), so only whole-run figures, which end at a standstill, are reported.
  return sec;
}

}  // namespace mocart::tools::real_odom
