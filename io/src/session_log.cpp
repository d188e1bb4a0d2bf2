#include "mocart/io/session_log.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"

#include <mocart/session_info_t.hpp>

#include <set>
#include <string_view>

namespace mocart::tools::session_log {

namespace {

enum class Kind { kOther, kPose, kTruth, kInfo, kMarkers, kMarkersSmoothed, kMocap, kEncoders, kGyro };

Kind kindOf(const std::string& c) {
  if (methodByChannel(c)) return Kind::kPose;
  if (c == channels::kGroundTruth) return Kind::kTruth;
  if (c == channels::kSessionInfo) return Kind::kInfo;
  if (c == channels::kMarkersWorld) return Kind::kMarkers;
  if (c == channels::kMarkersWorldSmoothed) return Kind::kMarkersSmoothed;
  if (c == channels::kMocap) return Kind::kMocap;
  if (c == channels::kEncoders) return Kind::kEncoders;
  if (c == channels::kGyro) return Kind::kGyro;
  return Kind::kOther;
}

SessionInfo infoFrom(const session_info_t& m) {
  SessionInfo i;
  i.utime = m.utime;
  i.scenario = m.scenario;
  i.seed = m.seed;
  i.path_kind = m.path_kind;
  i.direction = m.direction;
  i.path_length_m = m.path_length_m;
  i.closed = m.closed;
  i.speed_factor = m.speed_factor;
  i.start_utime = m.start_utime;
  return i;
}

}  // namespace

int64_t SessionLog::undecodableTotal() const {
  int64_t n = 0;
  for (const auto& [c, k] : undecodable) n += k;
  return n;
}

int64_t SessionLog::unknownTotal() const {
  int64_t n = 0;
  for (const auto& [c, k] : unknown_channels) n += k;
  return n;
}

namespace {
/// Decodes the event as a T (the wire check first) and hands it to store; false, with why, if it does not decode.
template <typename T, typename Store>
bool take(const LogEvent& ev, std::string& why, Store&& store) {
  const auto m = decode<T>(ev.data.data(), ev.data.size(), &why);
  if (!m) return false;
  store(*m);
  return true;
}

/// One event of a mocart channel of kind k into s (or skipped, if opt leaves its kind out); false if it does not
/// decode.
bool decodeInto(Kind k, const LogEvent& ev, const ReadOptions& opt, SessionLog& s, std::string& why) {
  switch (k) {
    case Kind::kPose:
      return take<cart_pose_t>(ev, why, [&s](const cart_pose_t& m) {
        const CartPose p = fromLcm(m);
        s.poses[p.method].push_back(p);
      });
    case Kind::kTruth:
      return take<ground_truth_t>(ev, why, [&s, &opt](const ground_truth_t& m) {
        s.truth.push_back(fromLcm(m));
        if (!opt.truth_markers) s.truth.back().markers.clear();
      });
    case Kind::kInfo: return take<session_info_t>(ev, why, [&s](const session_info_t& m) { s.info = infoFrom(m); });
    case Kind::kMarkers:
    case Kind::kMarkersSmoothed:
      return !opt.markers || take<markers_world_t>(ev, why, [&s, k](const markers_world_t& m) {
        (k == Kind::kMarkers ? s.markers_world : s.markers_world_smoothed).push_back(fromLcm(m));
      });
    case Kind::kMocap:
      return !opt.mocap ||
             take<mocap_frame_t>(ev, why, [&s](const mocap_frame_t& m) { s.mocap.push_back(fromLcm(m)); });
    case Kind::kEncoders:
      return !opt.inputs || take<encoders_t>(ev, why, [&s](const encoders_t& m) { s.encoders.push_back(fromLcm(m)); });
    case Kind::kGyro:
      return !opt.inputs || take<gyro_t>(ev, why, [&s](const gyro_t& m) { s.gyro.push_back(fromLcm(m)); });
    case Kind::kOther: break;
  }
  return true;
}
}  // namespace

SessionLog read(const std::string& path, const ReadOptions& opt) {
  SessionLog s;
  s.path = path;
  LogReader r(path);
  LogEvent ev;
  // The kind of each channel seen, looked up once per channel (a log has a handful of channels, millions of events).
  std::map<std::string, Kind, std::less<>> kinds;
  while (r.next(ev)) {
    if (s.events == 0) s.first_timestamp_us = ev.timestamp_us;
    s.last_timestamp_us = ev.timestamp_us;
    ++s.events;
    ++s.channel_counts[ev.channel];
    auto k = kinds.find(ev.channel);
    if (k == kinds.end()) k = kinds.emplace(ev.channel, kindOf(ev.channel)).first;
    if (k->second == Kind::kOther) {
      if (!channels::isMocart(ev.channel)) ++s.unknown_channels[ev.channel];
      continue;
    }
    std::string why;
    if (!decodeInto(k->second, ev, opt, s, why) && ++s.undecodable[ev.channel] == 1) {
      s.first_undecodable_why[ev.channel] = why;
    }
  }
  s.read_stats = r.stats();
  s.damage = r.damageReport();
  return s;
}

std::string skippedReport(const SessionLog& s) {
  std::string out;
  auto add = [&out](const std::string& line) { out += line + "\n"; };
  for (const auto& [c, n] : s.unknown_channels) {
    add("channel " + c + ": " + std::to_string(n) + " events (not a mocart channel: skipped)");
  }
  for (const auto& [c, n] : s.undecodable) {
    const auto w = s.first_undecodable_why.find(c);
    add("channel " + c + ": " + std::to_string(n) + " messages that do not decode, skipped (first: " +
        (w == s.first_undecodable_why.end() ? std::string("?") : w->second) + ")");
  }
  if (!s.damage.empty()) add(s.path + ": " + s.damage);
  return out;
}

std::string labelOf(const Marker& m) { return markerLabel(m); }

std::vector<std::string> markerLabels(const std::vector<WorldMarkers>& frames) {
  std::vector<std::string> out;
  std::set<std::string, std::less<>> seen;
  for (const WorldMarkers& f : frames) {
    for (const Marker& m : f.markers) {
      std::string l = labelOf(m);
      if (seen.insert(l).second) out.push_back(std::move(l));
    }
  }
  return out;
}

}  // namespace mocart::tools::session_log
