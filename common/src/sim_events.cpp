#include "mocart/sim_events.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"

#include <mocart/session_info_t.hpp>

#include <algorithm>

namespace mocart {

std::vector<SimEvent> simEvents(const sim::Scenario& sc, unsigned sensors, double speed_factor) {
  struct Tagged {
    SimEvent ev;
    int rank;
  };
  std::vector<Tagged> all;
  if (sensors & kSimTruth) {
    session_info_t info;
    info.scenario = sc.config().name;
    info.seed = static_cast<int64_t>(sc.seed());
    info.path_kind = sc.config().path_kind;
    info.direction = sc.path().closed() ? (sc.config().clockwise ? 1 : -1) : 0;
    info.path_length_m = sc.path().length();
    info.closed = sc.path().closed();
    info.speed_factor = speed_factor;
    info.start_utime = sc.start_us();
    for (int64_t s = 0; s <= static_cast<int64_t>(sc.duration_s()); ++s) {
      info.utime = sc.start_us() + s * 1000000;
      all.push_back({{info.utime, channels::kSessionInfo, encode(info)}, 0});
    }
    for (const auto& t : sc.truth()) all.push_back({{t.time_us, channels::kGroundTruth, encode(toLcm(t))}, 1});
  }
  if (sensors & kSimGyro) {
    for (const auto& g : sc.gyro()) all.push_back({{g.time_us, channels::kGyro, encode(toLcm(g))}, 2});
  }
  if (sensors & kSimEncoders) {
    for (const auto& e : sc.encoders()) all.push_back({{e.time_us, channels::kEncoders, encode(toLcm(e))}, 3});
  }
  if (sensors & kSimMocap) {
    for (const auto& f : sc.mocap()) all.push_back({{f.time_us, channels::kMocap, encode(toLcm(f))}, 4});
  }
  std::stable_sort(all.begin(), all.end(), [](const Tagged& a, const Tagged& b) {
    return a.ev.utime != b.ev.utime ? a.ev.utime < b.ev.utime : a.rank < b.rank;
  });
  std::vector<SimEvent> out;
  out.reserve(all.size());
  for (auto& t : all) out.push_back(std::move(t.ev));
  return out;
}

}  // namespace mocart
