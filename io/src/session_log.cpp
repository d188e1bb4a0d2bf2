#include "mocart/io/session_log.hpp"
#include "mocart/io/session_reader.hpp"

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/convert.hpp"

#include <mocart/session_info_t.hpp>

#include "mocart/core/safe_math.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <set>
#include <string_view>

namespace mocart::tools::session_log {

namespace {

enum class Kind { kOther, kPose, kTruth, kInfo, kMarkers, kMarkersSmoothed, kMocap, kEncoders, kGyro };

Kind kindOf(const std::string& c) {
  if (methodByChannel(c)) return Kind::kPose;
  if (c == channels::kGroundTruth) return Kind::kTruth;
  if (c == channels::kSessionInfo) return Kind::kInfo;
  // Marker channels in either form: the legacy one, or _POINTS with _LAYOUT (compact_markers.hpp).
  const std::string base = compact::markerChannel(c).base;
  if (base == channels::kMarkersWorld) return Kind::kMarkers;
  if (base == channels::kMarkersWorldSmoothed) return Kind::kMarkersSmoothed;
  if (base == channels::kMocap) return Kind::kMocap;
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

int64_t SessionLog::implausibleTotal() const {
  int64_t n = 0;
  for (const auto& [c, by] : skipped) {
    for (const auto& [why, t] : by) {
      if (why != kUndecodable) n = satAdd(n, t.n);
    }
  }
  return n;
}

namespace {

constexpr double kMaxSpeedMps = 100.0;  ///< a cart or a subject's foot moves less than this between two messages
constexpr double kPositionSlackM = 10.0;

bool finiteWithin(double v, double limit) { return std::isfinite(v) && std::abs(v) <= limit; }
bool plausible(const Marker& m) {
  return !m.visible || (m.p_m.allFinite() && m.p_m.cwiseAbs().maxCoeff() <= kMaxAbsPosition);
}
bool plausible(const std::vector<Marker>& ms) {
  return std::all_of(ms.begin(), ms.end(), [](const Marker& m) { return plausible(m); });
}

/// The messages of one numbered channel, decoded, waiting for the chain's verdict.
struct Stage {
  Kind kind = Kind::kOther;
  io::StreamChain chain;
  std::vector<CartPose> poses;
  std::vector<sim::TruthSample> truth;
  std::vector<WorldMarkers> markers;
  std::vector<MocapFrame> mocap;
  std::vector<EncoderSample> encoders;
  std::vector<GyroSample> gyro;
  std::unique_ptr<compact::MarkerChannel> reader;  ///< the marker kinds: either form, frames in order
};

/// The stage of a channel: its own, but a _LAYOUT channel's frames are its _POINTS channel's.
std::string stageKey(const std::string& c) {
  const compact::MarkerChannelName m = compact::markerChannel(c);
  return m.form == compact::MarkerForm::kLayout ? m.base + "_POINTS" : c;
}
/// Frames a marker reader has given up on for want of their layout.
int64_t lostForLayout(const compact::MarkerChannel& r) { return r.stream().withoutLayout() + r.stream().heldDropped(); }

io::ChainItem item(int64_t seq, int64_t utime, int64_t recv, double a = 0, double b = 0, double c = 0) {
  io::ChainItem it;
  it.seq = seq;
  it.stamp_us = utime;
  it.recv_us = recv;
  it.v = {a, b, c};
  return it;
}

/// Decodes the event as a T (the wire check first); false, with why, if it does not decode.
template <typename T>
std::optional<T> take(const LogEvent& ev, std::string& why) {
  return decode<T>(ev.data.data(), ev.data.size(), &why);
}

/// One message of a marker channel (either form) into its stage: each frame it makes ready (the compact form's
/// reader holds frames that came before their layout). Returns "" if taken, else the reason it was skipped.
const char* stageMarkers(Stage& st, const std::string& channel, const LogEvent& ev, std::string& why) {
  const int64_t t = ev.timestamp_us;
  const char* result = "";
  const int64_t lost = lostForLayout(*st.reader);
  bool ok = true;
  if (st.kind == Kind::kMocap) {
    ok = st.reader->feedMocap(channel, ev.data.data(), ev.data.size(), [&](const StampedMocap& f) {
      if (!plausible(f.sample.markers)) return void(result = kBadValues);
      st.chain.push(item(f.sample.seq, f.sample.time_us, t, static_cast<double>(f.sample.frame_number)));
      st.mocap.push_back(f.sample);
    });
  } else {
    ok = st.reader->feedWorld(channel, ev.data.data(), ev.data.size(), [&](const WorldMarkers& w, int64_t seq) {
      if (!plausible(w.markers)) return void(result = kBadValues);
      st.chain.push(item(seq, w.time_us, t, static_cast<double>(w.frame_number)));
      st.markers.push_back(w);
    });
  }
  if (!ok) why = "not a well-formed marker message, or not of its layout", result = kUndecodable;
  if (!*result && lostForLayout(*st.reader) > lost) result = kNoLayout;
  return result;
}

/// One event of a numbered channel into its stage (or nothing, if opt leaves its kind out). Returns "" if taken (or
/// left out), else the reason it was skipped (kUndecodable, why set; kBadValues).
const char* stageInto(Stage& st, const std::string& channel, const LogEvent& ev, const ReadOptions& opt,
                      std::string& why) {
  const int64_t t = ev.timestamp_us;
  switch (st.kind) {
    case Kind::kPose: {
      const auto m = take<cart_pose_t>(ev, why);
      if (!m) return kUndecodable;
      CartPose p = fromLcm(*m);
      const MethodInfo* own = methodByChannel(channel);
      // A method still initialising may say NaN; nothing says infinity or 1e300, nor another method's name.
      auto absurd = [](double v) { return !std::isnan(v) && !finiteWithin(v, kMaxAbsPosition); };
      if ((own && own->id != p.method) || absurd(p.x_m) || absurd(p.y_m) ||
          (p.valid && (std::isnan(p.x_m) || std::isnan(p.y_m)))) {
        return kBadValues;
      }
      st.chain.push(item(m->seq, m->utime, t, p.x_m, p.y_m, p.distance_m));
      st.poses.push_back(std::move(p));
      return "";
    }
    case Kind::kTruth: {
      const auto m = take<ground_truth_t>(ev, why);
      if (!m) return kUndecodable;
      sim::TruthSample x = fromLcm(*m);
      // A reference without heading (GPS) says NaN yaw; nothing says an infinite one.
      if (!finiteWithin(x.x_m, kMaxAbsPosition) || !finiteWithin(x.y_m, kMaxAbsPosition) || std::isinf(x.yaw_rad) ||
          x.stance < 0 || x.stance > 3 || !plausible(x.markers)) {
        return kBadValues;
      }
      if (!opt.truth_markers) x.markers.clear();
      st.chain.push(item(m->seq, m->utime, t, x.x_m, x.y_m, x.distance_m));
      st.truth.push_back(std::move(x));
      return "";
    }
    case Kind::kMarkers:
    case Kind::kMarkersSmoothed: return opt.markers ? stageMarkers(st, channel, ev, why) : "";
    case Kind::kMocap: return opt.mocap ? stageMarkers(st, channel, ev, why) : "";
    case Kind::kEncoders: {
      if (!opt.inputs) return "";
      const auto m = take<encoders_t>(ev, why);
      if (!m) return kUndecodable;
      st.chain.push(item(m->seq, m->utime, t, static_cast<double>(m->left_count), static_cast<double>(m->right_count)));
      st.encoders.push_back(fromLcm(*m));
      return "";
    }
    case Kind::kGyro: {
      if (!opt.inputs) return "";
      const auto m = take<gyro_t>(ev, why);
      if (!m) return kUndecodable;
      GyroSample g = fromLcm(*m);
      if (!finiteWithin(g.yaw_rate_radps, kMaxAbsRate) || !std::isfinite(g.dt_s)) return kBadValues;
      st.chain.push(item(m->seq, m->utime, t));
      st.gyro.push_back(g);
      return "";
    }
    case Kind::kInfo:
    case Kind::kOther: break;
  }
  return "";
}

/// The chain's members of v, in log order, appended to out.
template <class T>
void keepGood(const io::StreamChain& c, std::vector<T>& v, std::vector<T>& out) {
  for (size_t i = 0; i < v.size(); ++i) {
    if (c.good(i)) out.push_back(std::move(v[i]));
  }
  v.clear();
}

/// Every stage's chain decided: its members into s, its junk counted.
void settle(std::map<std::string, Stage, std::less<>>& stages, SessionLog& s) {
  for (auto& [c, st] : stages) {
    // Frames still held at the end: their layout never came.
    if (st.reader && st.reader->stream().held()) {
      io::Tally& t = s.skipped[c][kNoLayout];
      for (size_t i = 0; i < st.reader->stream().held(); ++i) t.add(s.last_timestamp_us);
    }
    st.chain.finish();
    keepGood(st.chain, st.truth, s.truth);
    keepGood(st.chain, st.markers, st.kind == Kind::kMarkers ? s.markers_world : s.markers_world_smoothed);
    keepGood(st.chain, st.mocap, s.mocap);
    keepGood(st.chain, st.encoders, s.encoders);
    keepGood(st.chain, st.gyro, s.gyro);
    if (!st.poses.empty()) keepGood(st.chain, st.poses, s.poses[st.poses.front().method]);
    if (st.chain.size() == 0) continue;
    s.chains[c] = st.chain.stats();
    for (int j = 0; j < io::kJunkKinds; ++j) {
      const io::Tally& t = st.chain.stats().junk[static_cast<size_t>(j)];
      if (t.n) s.skipped[c][junkReason(c, static_cast<io::Junk>(j))].add(t);
    }
  }
}

}  // namespace

std::string junkReason(const std::string& channel, io::Junk j) {
  if (j != io::Junk::kCounter) return io::junkName(j);
  const Kind k = kindOf(channel);
  if (k == Kind::kMarkers || k == Kind::kMarkersSmoothed || k == Kind::kMocap) return "frame number";
  if (k == Kind::kEncoders) return "wheel counts";
  if (k == Kind::kPose || k == Kind::kTruth) return "position";
  return io::junkName(j);
}

io::ChainConfig chainConfig(const std::string& channel, bool counters) {
  io::ChainConfig c;
  if (!counters) return c;
  switch (kindOf(channel)) {
    case Kind::kMarkers:
    case Kind::kMarkersSmoothed:
    case Kind::kMocap:
      c.counters = 1;
      c.counter[0] = {true, 10000.0, 100.0};  // a frame number rises, at most 10 kHz
      break;
    case Kind::kEncoders:
      c.counters = 2;  // cumulative ticks: at most 10^7 a second (2400 rev/s at 4096 a revolution), + 10^4
      c.counter[0] = c.counter[1] = {false, 1e7, 1e4};
      break;
    case Kind::kPose:
    case Kind::kTruth:
      c.counters = 3;  // x, y and the distance travelled
      c.counter[0] = c.counter[1] = c.counter[2] = {false, kMaxSpeedMps, kPositionSlackM};
      break;
    default: break;
  }
  return c;
}

SessionLog read(const std::string& path, const ReadOptions& opt) {
  SessionLog s;
  s.path = path;
  io::SessionReader r(path);  // with the input it was computed from, when it names one (LOG_SOURCE)
  s.source = r.sourcePath();
  LogEvent ev;
  // The kind of each channel seen, looked up once per channel (a log has a handful of channels, millions of events).
  std::map<std::string, Kind, std::less<>> kinds;
  std::map<std::string, Stage, std::less<>> stages;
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
    const char* skip = "";
    if (k->second == Kind::kInfo) {
      if (auto m = decode<session_info_t>(ev.data.data(), ev.data.size(), &why)) {
        s.info = infoFrom(*m);
      } else {
        skip = kUndecodable;
      }
    } else {
      const std::string key = stageKey(ev.channel);
      auto st = stages.find(key);
      if (st == stages.end()) {
        st = stages.emplace(key, Stage{}).first;
        st->second.kind = k->second;
        st->second.chain = io::StreamChain(chainConfig(key, true));
        if (k->second == Kind::kMarkers || k->second == Kind::kMarkersSmoothed || k->second == Kind::kMocap)
          st->second.reader = std::make_unique<compact::MarkerChannel>(compact::markerChannel(key).base);
      }
      skip = stageInto(st->second, ev.channel, ev, opt, why);
    }
    if (*skip) s.skipped[ev.channel][skip].add(ev.timestamp_us);
    if (skip == kUndecodable && ++s.undecodable[ev.channel] == 1) s.first_undecodable_why[ev.channel] = why;
  }
  settle(stages, s);
  s.read_stats = r.stats();
  s.damage = r.damageReport();
  return s;
}

std::string when(const io::Tally& t, int64_t t0_us) {
  char b[96];
  std::snprintf(b, sizeof b, "first at %.2f s, last at %.2f s", usToSeconds(satSub(t.first_us, t0_us)),
                usToSeconds(satSub(t.last_us, t0_us)));
  return b;
}

std::string describeJunk(const std::map<std::string, io::Tally>& by_reason, int64_t t0_us, bool undecodable_too) {
  io::Tally all;
  std::string parts;
  for (const auto& [why, t] : by_reason) {
    if ((why == kUndecodable && !undecodable_too) || t.n == 0) continue;
    all.add(t);
    parts += (parts.empty() ? "" : ", ") + why + " " + std::to_string(t.n);
  }
  if (all.n == 0) return "";
  return std::to_string(all.n) + (undecodable_too ? " messages (" : " implausible messages (") + parts + "; " +
         when(all, t0_us) + ")";
}

std::string skippedReport(const SessionLog& s) {
  std::string out;
  auto add = [&out](const std::string& line) { out += line + "\n"; };
  for (const auto& [c, n] : s.unknown_channels) {
    add("channel " + c + ": " + std::to_string(n) + " events (not a mocart channel: skipped)");
  }
  for (const auto& [c, n] : s.undecodable) {
    const auto w = s.first_undecodable_why.find(c);
    std::string line = "channel " + c + ": " + std::to_string(n) + " messages that do not decode, skipped (first: " +
                       (w == s.first_undecodable_why.end() ? std::string("?") : w->second);
    const auto t = s.skipped.find(c);
    if (t != s.skipped.end() && t->second.count(kUndecodable)) {
      line += "; " + when(t->second.at(kUndecodable), s.first_timestamp_us);
    }
    add(line + ")");
  }
  for (const auto& [c, by] : s.skipped) {
    const std::string j = describeJunk(by, s.first_timestamp_us);
    if (!j.empty()) add("channel " + c + ": " + j + ", skipped");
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
