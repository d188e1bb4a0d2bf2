// The one way mocart-import writes a converted session (the LCM-log and ROS-bag importers): SESSION_INFO at the first
// event, the events in the order given, SESSION_INFO again at the last event (mocart-eval takes the last one), every
// message counted per channel. Out: any event type with log_us, channel and bytes. And the one way they say which
// inputs the estimator waits for in the session file they write (estimator.inputs), the robot's geometry in it, and
// what SESSION_INFO says of an imported file.
#pragma once

#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/config_table.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"

#include <mocart/ground_truth_t.hpp>
#include <mocart/session_info_t.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mocart::tools::import_detail {

/// Nothing is written for no events. info's start_utime and utime become the first event's time.
template <class Out>
void writeSession(LogWriter& writer, session_info_t info, const std::vector<Out>& out,
                  std::map<std::string, int64_t>& written) {
  if (out.empty()) return;
  info.start_utime = out.front().log_us;
  info.utime = info.start_utime;
  const auto info_bytes = encode(info);
  writer.write(out.front().log_us, channels::kSessionInfo, info_bytes);
  for (const auto& o : out) {
    writer.write(o.log_us, o.channel, o.bytes);
    ++written[o.channel];
  }
  writer.write(out.back().log_us, channels::kSessionInfo, info_bytes);
  written[channels::kSessionInfo] = 2;
}

/// SESSION_INFO of an imported file: no seed, path kind "file", open, speed factor 1; its scenario as given, else
/// kind/the file's name.
inline session_info_t fileSessionInfo(const std::string& scenario, const std::string& kind, const std::string& source) {
  session_info_t info{};
  info.scenario = scenario.empty() ? kind + "/" + source.substr(source.rfind('/') + 1) : scenario;
  info.seed = -1;
  info.path_kind = "file";
  info.closed = false;
  info.direction = 0;
  info.path_length_m = 0.0;
  info.speed_factor = 1.0;
  return info;
}

/// A GROUND_TRUTH message of an imported reference: a pose without stance or markers.
inline ground_truth_t truthMessage(int64_t utime, int64_t seq, double x, double y, double yaw, double dist,
                                   double speed, double yaw_rate) {
  ground_truth_t m{};
  m.utime = utime;
  m.seq = seq;
  m.x_m = x;
  m.y_m = y;
  m.yaw_rad = yaw;
  m.forward_speed_mps = speed;
  m.yaw_rate_radps = yaw_rate;
  m.distance_m = dist;
  m.stance = ground_truth_t::STANCE_NONE;
  m.num_markers = 0;
  return m;
}

/// cfg's estimator.inputs set to these input names (core/registry.hpp).
inline void setInputs(SessionConfig& cfg, const std::vector<std::string>& names) {
  cfg.estimator.expected.fill(false);
  for (const auto& n : names) cfg.estimator.expected[static_cast<int>(inputByName(n)->stream)] = true;
}

/// cfg's wheel geometry as the `cart:` keys of root: the geometry alone. What calibration would leave unknown (the
/// section's rolling noise and s.d. keys) nobody measured for an imported robot: it keeps the conservative defaults.
inline void setGeometry(YAML::Node& root, const SessionConfig& cfg) {
  for (const char* k : {"left_wheel_diameter_m", "right_wheel_diameter_m", "counts_per_rev", "wheel_separation_m"})
    config::setKey(root, std::string("cart.") + k, cfg);
}

}  // namespace mocart::tools::import_detail
