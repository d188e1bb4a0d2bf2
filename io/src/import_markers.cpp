// mocart-import for marker files (C3D, TRC): the file's frames as MOCAP messages in the cart frame, a session file
// for the foot method. See import.hpp and docs/real_data.md "Marker files".
#include "import_write.hpp"
#include "mocart/analysis/real_foot.hpp"
#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/config.hpp"
#include "mocart/config_table.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/io/import.hpp"
#include "mocart/io/marker_files.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include <mocart/ground_truth_t.hpp>
#include <mocart/session_info_t.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace mocart::tools::import {
namespace {

Eigen::Vector3d axis(const std::string& name, const char* key) {
  static const std::map<std::string, Eigen::Vector3d> axes{
      {"x", Eigen::Vector3d::UnitX()},   {"y", Eigen::Vector3d::UnitY()},   {"z", Eigen::Vector3d::UnitZ()},
      {"-x", -Eigen::Vector3d::UnitX()}, {"-y", -Eigen::Vector3d::UnitY()}, {"-z", -Eigen::Vector3d::UnitZ()}};
  const auto it = axes.find(name);
  if (it == axes.end()) throw ConfigError("command line", key, "expected x, y, z, -x, -y or -z; got '" + name + "'");
  return it->second;
}

struct FootSet {
  const char* name;
  std::vector<std::string> left, right;
};
/// Foot marker sets of the systems and models in ../shared/data and of mocart's simulation (heel first).
const std::vector<FootSet>& knownFeet() {
  static const std::vector<FootSet> s{
      {"Qualisys (Qualisys.c3d)", {"L_FCC", "L_FM1", "L_FM5"}, {"R_FCC", "R_FM1", "R_FM5"}},
      {"Plug-in Gait (walk.c3d)", {"LHEE", "LTOE"}, {"RHEE", "RTOE"}},
      {"OpenSim gait2392 (subject01_walk1.trc)",
       {"L.Heel", "L.Midfoot.Sup", "L.Midfoot.Lat", "L.Toe.Tip"},
       {"R.Heel", "R.Midfoot.Sup", "R.Midfoot.Lat", "R.Toe.Tip"}},
      {"mocart simulation", {"L_HEEL", "L_INSTEP", "L_TOE"}, {"R_HEEL", "R_INSTEP", "R_TOE"}},
  };
  return s;
}

bool hasAll(const drivers::MarkerFile& f, const std::vector<std::string>& labels) {
  for (const auto& l : labels) {
    if (std::find(f.labels.begin(), f.labels.end(), l) == f.labels.end()) return false;
  }
  return !labels.empty();
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

Eigen::Matrix3d axesToCart(const std::string& up, const std::string& forward) {
  const Eigen::Vector3d z = axis(up, "--up"), x = axis(forward, "--forward");
  if (std::abs(z.dot(x)) > 0.5) throw ConfigError("command line", "--forward", "parallel to --up (" + up + ")");
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = z.cross(x).transpose();
  r.row(2) = z.transpose();
  return r;  // file vector -> cart vector
}

namespace {

/// The foot markers: --left/--right (every label must be in the file), else the first known set the file has.
void chooseFeet(const drivers::MarkerFile& f, const MarkerImportOptions& opt, const std::string& source,
                MarkerImportStats& st) {
  if (!opt.left.empty() || !opt.right.empty()) {
    if (opt.left.empty() || opt.right.empty()) {
      throw ConfigError("command line", "--left-markers/--right-markers", "give both feet");
    }
    for (const auto* side : {&opt.left, &opt.right}) {
      for (const auto& l : *side) {
        if (!hasAll(f, {l})) throw InputError(source + ": no marker labelled '" + l + "' (from the command line)");
      }
    }
    st.left = opt.left, st.right = opt.right, st.feet_source = "--left-markers/--right-markers";
    return;
  }
  for (const FootSet& s : knownFeet()) {
    if (hasAll(f, s.left) && hasAll(f, s.right)) {
      st.left = s.left, st.right = s.right, st.feet_source = s.name;
      return;
    }
  }
  throw InputError(source + ": no known foot marker set among its " + std::to_string(f.labels.size()) + " labels (" +
                   joined(f.labels) + "): name them with --left-markers and --right-markers");
}

/// The file's axes to the cart's (auto: the format's convention; forward = walk: the feet's overall motion), and the
/// stance height from the file.
void chooseAxes(const drivers::MarkerFile& f, const std::string& format, const MarkerImportOptions& opt,
                MarkerImportStats& st) {
  std::vector<std::string> feet = st.left;
  feet.insert(feet.end(), st.right.begin(), st.right.end());
  const real_foot::MarkerFrames frames{f.labels, f.times_s, f.frames_m};
  const std::string up = opt.up != "auto" ? opt.up : format == "trc" ? "y" : "z";
  const std::string fwd = opt.forward != "auto" ? opt.forward : format == "trc" ? "x" : "walk";
  if (fwd == "walk") {
    const Eigen::Vector3d u = axis(up, "--up");
    const Eigen::Matrix3d up_to_z = axesToCart(up, std::abs(u.x()) > 0.5 ? "y" : "x");
    st.to_cart = real_foot::alignWalkWithX(frames, up_to_z, feet);
    const Eigen::Matrix3d yaw = st.to_cart * up_to_z.transpose();
    st.walk_yaw_deg = std::atan2(yaw(1, 0), yaw(0, 0)) * 180.0 / kPi;
  } else {
    st.to_cart = axesToCart(up, fwd);
  }
  const double margin = opt.stance_margin_m >= 0 ? opt.stance_margin_m : format == "trc" ? 0.05 : 0.015;
  st.stance_max_height_m = real_foot::footConfigFor(frames, st.to_cart, st.left, st.right, margin).stance_max_height_m;
}

/// Frame k as a MOCAP message at t0 + its time, in the cart frame; its markers counted seen or occluded.
StampedMocap mocapFrame(const drivers::MarkerFile& f, size_t k, int64_t t0, MarkerImportStats& st) {
  StampedMocap s;
  MocapFrame& m = s.sample;
  m.time_us = t0 + static_cast<int64_t>(std::llround(f.times_s[k] * 1e6));
  m.seq = static_cast<int64_t>(k);
  m.frame_number = static_cast<int64_t>(k);
  s.device_utime = 0;  // the file's times are the utime
  s.recv_utime = m.time_us;
  m.markers.reserve(f.labels.size());
  for (size_t i = 0; i < f.labels.size(); ++i) {
    Marker mk;
    mk.label = f.labels[i];
    mk.id = static_cast<int32_t>(i);
    mk.visible = f.frames_m[k][i].allFinite();
    mk.p_m = mk.visible ? Eigen::Vector3d(st.to_cart * f.frames_m[k][i]) : f.frames_m[k][i];
    mk.residual_m = k < f.residuals_m.size() && i < f.residuals_m[k].size() ? f.residuals_m[k][i] : kNaN;
    ++(mk.visible ? st.visible : st.occluded);
    m.markers.push_back(std::move(mk));
  }
  return s;
}

}  // namespace

MarkerImportStats importMarkers(const drivers::MarkerFile& f, const std::string& format, LogWriter& writer,
                                const MarkerImportOptions& opt, const std::string& source) {
  MarkerImportStats st;
  st.format = format;
  st.rate_hz = f.rate_hz;
  st.units = f.units;
  st.events = static_cast<int64_t>(f.events.size());
  if (f.frames_m.empty()) throw InputError(source + ": no frames");
  chooseFeet(f, opt, source, st);
  chooseAxes(f, format, opt, st);

  // Frames: as real_foot::runFoot builds them (its times, rounded to us), at kMarkerFileStartUtime.
  const int64_t t0 = kMarkerFileStartUtime;
  session_info_t info = import_detail::fileSessionInfo(opt.scenario, "markers", source);
  info.start_utime = t0;
  info.utime = t0;
  const auto info_bytes = encode(info);
  writer.write(t0, channels::kSessionInfo, info_bytes);
  int64_t last = t0;
  compact::MarkerChannelWriter mocap(channels::kMocap);  // MOCAP_LAYOUT when due, then MOCAP_POINTS
  for (size_t k = 0; k < f.frames_m.size(); ++k) {
    const StampedMocap m = mocapFrame(f, k, t0, st);
    const int64_t utime = m.sample.time_us;
    mocap.writeMocap(m, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t t) {
      writer.write(t, ch, b);
      ++st.written[ch];
    });
    if (opt.still) {
      // The cart at rest at the origin.
      const ground_truth_t g = import_detail::truthMessage(utime, static_cast<int64_t>(k), 0, 0, 0, 0, 0, 0);
      writer.write(utime, channels::kGroundTruth, encode(g));
      ++st.written[channels::kGroundTruth];
    }
    last = utime;
  }
  writer.write(last, channels::kSessionInfo, info_bytes);
  st.written[channels::kSessionInfo] = 2;
  writer.close();
  st.frames = static_cast<int64_t>(f.frames_m.size());
  st.markers = static_cast<int64_t>(f.labels.size());
  return st;
}

std::string markerSessionYaml(const MarkerImportStats& s, const std::string& source) {
  SessionConfig cfg;
  import_detail::setInputs(cfg, {"mocap"});
  cfg.estimator.markers_method = Method::kFoot;
  cfg.estimator.foot.left_markers = s.left;
  cfg.estimator.foot.right_markers = s.right;
  cfg.estimator.foot.stance_max_height_m = s.stance_max_height_m;
  YAML::Node root;
  for (const char* k : {"estimator.inputs", "estimator.markers_method", "estimator.foot.left_markers",
                        "estimator.foot.right_markers", "estimator.foot.stance_max_height_m"}) {
    config::setKey(root, k, cfg);
  }
  std::ostringstream rate;
  rate << s.rate_hz;
  return config::emit(
      root, {"mocart session for the marker file " + source + " (" + s.format + ", " + rate.str() +
                 " Hz), imported by mocart-import",
             "foot markers: " + s.feet_source + "; stance height: the lowest foot marker in the file + margin",
             "estimator.inputs: a marker file has no wheels and no gyro",
             "estimator.markers_method: the world-frame markers placed with the foot method (fused needs wheels)"});
}

std::string markerReport(const MarkerImportStats& s) {
  std::ostringstream o;
  char b[400];
  std::snprintf(b, sizeof b,
                "%s marker file: %lld frames at %g Hz, %lld markers (%s), %lld samples seen, %lld occluded\n"
                "  feet (%s): left %s, right %s; stance below %.4f m\n",
                s.format.c_str(), static_cast<long long>(s.frames), s.rate_hz, static_cast<long long>(s.markers),
                s.units.c_str(), static_cast<long long>(s.visible), static_cast<long long>(s.occluded),
                s.feet_source.c_str(), joined(s.left).c_str(), joined(s.right).c_str(), s.stance_max_height_m);
  o << b;
  const Eigen::Matrix3d& r = s.to_cart;
  std::snprintf(b, sizeof b, "  file -> cart rows [%.3f %.3f %.3f; %.3f %.3f %.3f; %.3f %.3f %.3f]", r(0, 0), r(0, 1),
                r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2));
  o << b << (s.walk_yaw_deg != 0 ? " (forward = the walk, " + std::to_string(s.walk_yaw_deg) + " deg about up)" : "")
    << "\n";
  for (const auto& [c, n] : s.written) o << "  wrote " << c << " " << n << "\n";
  if (s.events)
    o << "  gait events in the file: " << s.events << " (not imported: mocart-eval scores them from the file)\n";
  return o.str();
}

}  // namespace mocart::tools::import
