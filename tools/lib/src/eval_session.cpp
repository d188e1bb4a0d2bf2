#include "mocart/tools/eval_session.hpp"

#include "mocart/io/session_log.hpp"

#include <utility>

namespace mocart::eval {

SessionData readSession(const std::string& path) {
  tools::session_log::ReadOptions ro;  // poses, truth's poses and SESSION_INFO only
  ro.markers = false;
  ro.mocap = false;
  ro.truth_markers = false;
  tools::session_log::SessionLog s = tools::session_log::read(path, ro);
  SessionData d;
  d.log_path = path;
  if (s.info) {
    tools::session_log::copyPath(*s.info, d);
    d.seed = s.info->seed;
  }
  d.truth.reserve(s.truth.size());
  for (const auto& t : s.truth) d.truth.push_back({t.time_us, t.x_m, t.y_m, t.yaw_rad, t.distance_m, t.speed_mps});
  d.poses = std::move(s.poses);
  d.channel_counts = std::move(s.channel_counts);
  d.unknown_channels = std::move(s.unknown_channels);
  d.undecodable = s.undecodableTotal();
  for (const auto& [c, by] : s.skipped) {
    const std::string j = tools::session_log::describeJunk(by, s.first_timestamp_us);
    if (!j.empty()) d.junk.push_back(c + ": " + j + ", skipped");
  }
  d.damage = s.damage;
  return d;
}

}  // namespace mocart::eval
