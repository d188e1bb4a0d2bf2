// mocart-simlog's logic: a simulated session (scenario, seed, start) written straight into an LCM log, the same
// bytes the drivers publish (mocart::simEvents); the request can be read back from a recorded session's SESSION_INFO.
#pragma once

#include "mocart/config.hpp"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace mocart::tools::simlog {

struct Request {
  std::string scenario = "rectangle_cw";  ///< rectangle_cw, rectangle_ccw, straight_<L>m, shuttle, file
  uint64_t seed = 1;
  int64_t start_utime = 1700000000000000;  ///< session start, us since epoch (fixed: logs are reproducible)
  std::string path_file;                   ///< waypoints CSV for the scenario "file"
};

/// The request that regenerates a recorded simulated session: scenario, seed and start from its first decodable
/// SESSION_INFO; path_file is kept. mocart::InputError if the log has none (not a simulated session).
Request like(const std::string& log, Request base = {});

struct Written {
  size_t events = 0;
  double duration_s = 0, path_length_m = 0;
};

/// The scenario's duration (s) and path length (m); nothing is written.
Written describe(const Request& r, const SessionConfig& session);
/// Writes the whole session (every sensor, ground truth, SESSION_INFO) into out.
Written write(const Request& r, const SessionConfig& session, const std::string& out,
              const std::function<void(double done_s, double total_s)>& on_progress = {});

}  // namespace mocart::tools::simlog
