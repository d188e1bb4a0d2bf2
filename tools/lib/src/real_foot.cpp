#include "mocart/tools/real_foot.hpp"

#include "marker_files.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>

#include <unistd.h>

namespace mocart::tools::real_foot {

namespace {

constexpr double kNaNd = std::numeric_limits<double>::quiet_NaN();
constexpr double kPiD = 3.14159265358979323846;
/// The C3D walks' stance height: the lowest foot marker in the file plus this (a standing trial's figure). The
/// overground walks' toe markers clear the floor by only 2-3 cm in swing (walk.c3d), so the margin is small.
constexpr double kC3dStanceMarginM = 0.015;
/// The treadmill TRC's: its heel and toe markers stand 3-7 cm high; 5 cm above the lowest.
constexpr double kTrcStanceMarginM = 0.05;

/// Indices of these labels in the file (missing labels are left out).
std::vector<size_t> labelIndices(const drivers::MarkerFile& f, const std::vector<std::string>& labels) {
  std::vector<size_t> out;
  for (const std::string& l : labels) {
    const auto it = std::find(f.labels.begin(), f.labels.end(), l);
    if (it != f.labels.end()) out.push_back(static_cast<size_t>(it - f.labels.begin()));
  }
  return out;
}

/// Mean position of the markers seen in frame k, NaN if none.
Eigen::Vector3d meanOf(const drivers::MarkerFile& f, size_t k, const std::vector<size_t>& idx) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (size_t i : idx) {
    if (f.frames_m[k][i].allFinite()) sum += f.frames_m[k][i], ++n;
  }
  return n > 0 ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Constant(kNaNd);
}

/// The feet's overall displacement (file frame): mean foot position, first to last frame where any is seen.
Eigen::Vector3d walkDisplacement(const drivers::MarkerFile& f, const std::vector<size_t>& idx) {
  Eigen::Vector3d first = Eigen::Vector3d::Constant(kNaNd), last = first;
  for (size_t k = 0; k < f.frames_m.size(); ++k) {
    const Eigen::Vector3d m = meanOf(f, k, idx);
    if (!m.allFinite()) continue;
    if (!first.allFinite()) first = m;
    last = m;
  }
  return last - first;
}

bool isLeft(const drivers::MarkerEvent& e) {
  return e.context.empty() ? (!e.label.empty() && e.label[0] == 'L') : e.context == "Left";
}
bool isHeelStrike(const drivers::MarkerEvent& e) {
  return e.label.find("Strike") != std::string::npos || e.label.find("HS") != std::string::npos;
}
bool isToeOff(const drivers::MarkerEvent& e) {
  return e.label.find("Off") != std::string::npos || e.label.find("TO") != std::string::npos;
}

std::string pct(double x) {
  std::ostringstream os;
  os.precision(3);
  os << x;
  return os.str();
}

}  // namespace

FootConfig footConfigFor(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_cart,
                         const std::vector<std::string>& left, const std::vector<std::string>& right, double margin_m) {
  FootConfig c;
  c.left_markers = left;
  c.right_markers = right;
  std::vector<std::string> all = left;
  all.insert(all.end(), right.begin(), right.end());
  double floor = std::numeric_limits<double>::infinity();
  for (const auto& fr : f.frames_m) {
    for (size_t i : labelIndices(f, all)) {
      if (fr[i].allFinite()) floor = std::min(floor, (to_cart * fr[i]).z());
    }
  }
  if (std::isfinite(floor)) c.stance_max_height_m = std::max(1e-3, floor + margin_m);
  return c;
}

Eigen::Matrix3d alignWalkWithX(const drivers::MarkerFile& f, const Eigen::Matrix3d& up_to_z,
                               const std::vector<std::string>& foot_labels) {
  const Eigen::Vector3d d = up_to_z * walkDisplacement(f, labelIndices(f, foot_labels));
  if (!d.allFinite() || d.head<2>().norm() < 1e-6) return up_to_z;
  const double yaw = std::atan2(d.y(), d.x());
  return Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * up_to_z;
}

FootRun runFoot(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_cart, const FootConfig& c) {
  FootReferenced est(c);
  est.recordHistory(f.frames_m.size() + 1);
  FootRun r;
  bool started = false;
  for (size_t k = 0; k < f.frames_m.size(); ++k) {
    MocapFrame m;
    m.time_us = static_cast<int64_t>(std::llround(f.times_s[k] * 1e6));
    m.frame_number = static_cast<int64_t>(k);
    for (size_t i = 0; i < f.labels.size(); ++i) {
      Marker mk;
      mk.label = f.labels[i];
      mk.visible = f.frames_m[k][i].allFinite();
      mk.p_m = mk.visible ? Eigen::Vector3d(to_cart * f.frames_m[k][i]) : f.frames_m[k][i];
      m.markers.push_back(mk);
    }
    r.steps.push_back(est.update(m));
    r.times_s.push_back(f.times_s[k]);
    const CartPose fp = est.filteredPose();
    r.filtered_m.push_back(fp.distance_m);
    r.filtered_mps.push_back(fp.forward_speed_mps);
    r.raw_m.push_back(est.rawPose().distance_m);
    if (!started && est.filterStarted()) {
      started = true;
      r.filter_start_s = f.times_s[k];
    }
  }
  if (!started) r.filter_start_s = f.times_s.empty() ? 0.0 : f.times_s.back();
  for (const FootSmoothedStep& s : est.smoothed()) {
    r.smoothed_m.push_back(s.distance_m);
    r.smoothed_mps.push_back(s.speed_mps);
  }
  std::vector<std::string> all = c.left_markers;
  all.insert(all.end(), c.right_markers.begin(), c.right_markers.end());
  r.walked_m = walkDisplacement(f, labelIndices(f, all)).norm();
  return r;
}

Speeds meanSpeeds(const FootRun& r) {
  Speeds s;
  if (r.times_s.size() < 2) return s;
  const size_t n = r.times_s.size();
  size_t k0 = 0;
  while (k0 + 1 < n && r.times_s[k0] < r.filter_start_s) ++k0;
  s.from_s = r.times_s[k0];
  s.to_s = r.times_s[n - 1];
  const double dt = s.to_s - s.from_s;
  s.raw_mps = (r.raw_m[n - 1] - r.raw_m[0]) / (r.times_s[n - 1] - r.times_s[0]);
  if (dt > 0) {
    s.filtered_mps = (r.filtered_m[n - 1] - r.filtered_m[k0]) / dt;
    // The smoother has one step per frame the filter stepped (frames with a repeated time add none).
    if (r.smoothed_m.size() == n) s.smoothed_mps = (r.smoothed_m[n - 1] - r.smoothed_m[k0]) / dt;
  }
  return s;
}

EventTiming scoreEvents(const FootRun& r, const std::vector<drivers::MarkerEvent>& events, bool heel_strike,
                        double window_s) {
  EventTiming t;
  double sum = 0;
  for (const drivers::MarkerEvent& e : events) {
    if (heel_strike ? !isHeelStrike(e) : !isToeOff(e)) continue;
    // Only events inside the recording can be detected.
    if (r.times_s.empty() || e.time_s < r.times_s.front() || e.time_s > r.times_s.back()) continue;
    ++t.events;
    const Foot foot = isLeft(e) ? Foot::kLeft : Foot::kRight;
    double best = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < r.steps.size(); ++k) {
      const Foot d = heel_strike ? r.steps[k].touch_down : r.steps[k].lift_off;
      if (d == foot && std::abs(r.times_s[k] - e.time_s) < std::abs(best)) best = r.times_s[k] - e.time_s;
    }
    if (std::abs(best) > window_s) continue;
    ++t.matched;
    sum += std::abs(best);
    t.max_abs_s = std::max(t.max_abs_s, std::abs(best));
  }
  if (t.matched > 0) t.mean_abs_s = sum / t.matched;
  return t;
}

EventTiming scoreGaitEvents(const std::vector<gait::GaitEvent>& detected,
                            const std::vector<drivers::MarkerEvent>& events, bool heel_strike, double first_s,
                            double last_s, double window_s) {
  EventTiming t;
  double sum = 0;
  const gait::EventKind kind = heel_strike ? gait::EventKind::kFootStrike : gait::EventKind::kFootOff;
  for (const drivers::MarkerEvent& e : events) {
    if (heel_strike ? !isHeelStrike(e) : !isToeOff(e)) continue;
    if (e.time_s < first_s || e.time_s > last_s) continue;  // only events inside the recording can be detected
    ++t.events;
    const Foot foot = isLeft(e) ? Foot::kLeft : Foot::kRight;
    double best = std::numeric_limits<double>::infinity();
    for (const gait::GaitEvent& d : detected) {
      const double dt = static_cast<double>(d.time_us) * 1e-6 - e.time_s;
      if (d.foot == foot && d.kind == kind && std::abs(dt) < std::abs(best)) best = dt;
    }
    if (std::abs(best) > window_s) continue;
    ++t.matched;
    sum += std::abs(best);
    t.max_abs_s = std::max(t.max_abs_s, std::abs(best));
  }
  if (t.matched > 0) t.mean_abs_s = sum / t.matched;
  return t;
}

std::vector<gait::GaitFrame> gaitFrames(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_world) {
  std::vector<gait::GaitFrame> out;
  out.reserve(f.frames_m.size());
  for (size_t k = 0; k < f.frames_m.size(); ++k) {
    gait::GaitFrame g{static_cast<int64_t>(std::llround(f.times_s[k] * 1e6)), {}};
    for (size_t i = 0; i < f.labels.size(); ++i) {
      Marker mk;
      mk.label = f.labels[i];
      mk.id = static_cast<int32_t>(i);
      mk.visible = f.frames_m[k][i].allFinite();
      mk.p_m = mk.visible ? Eigen::Vector3d(to_world * f.frames_m[k][i]) : f.frames_m[k][i];
      g.markers.push_back(mk);
    }
    out.push_back(std::move(g));
  }
  return out;
}

namespace {

/// Foot strike and foot off timing against the file's stored events: the gait detector (analysis/gait.hpp, the foot
/// velocity algorithm) and, before it, the foot-referenced method's stance logic.
void addEventFigures(real_data::Section& sec, const std::string& dataset, const FootRun& r,
                     const drivers::MarkerFile& f, const std::vector<std::string>& left,
                     const std::vector<std::string>& right) {
  const std::vector<gait::GaitEvent> detected =
      gait::detectEvents(gaitFrames(f, Eigen::Matrix3d::Identity()), gait::FootLabels{left, right});
  const double first = f.times_s.empty() ? 0.0 : f.times_s.front(), last = f.times_s.empty() ? 0.0 : f.times_s.back();
  for (bool hs : {true, false}) {
    const std::string kind = hs ? "foot strike" : "foot off";
    const EventTiming a = scoreGaitEvents(detected, f.events, hs, first, last);
    const std::string note_a = std::to_string(a.matched) + " of " + std::to_string(a.events) +
                               " stored events matched within 0.25 s; detection: the foot velocity algorithm "
                               "(analysis/gait.hpp, defaults)";
    sec.figures.push_back({dataset, kind + " timing, mean |error|", "gait", a.mean_abs_s * 1e3, 0.0, "ms", note_a});
    sec.figures.push_back({dataset, kind + " timing, largest |error|", "gait", a.max_abs_s * 1e3, 0.0, "ms", note_a});
    const EventTiming b = scoreEvents(r, f.events, hs);
    const std::string note_b = std::to_string(b.matched) + " of " + std::to_string(b.events) +
                               " stored events matched within 0.25 s; detection (before the gait detector): the "
                               "foot's lowest marker crossing stance_max_height_m (lowest foot marker + 1.5 cm)";
    sec.figures.push_back(
        {dataset, kind + " timing, mean |error|, stance logic", "foot", b.mean_abs_s * 1e3, 0.0, "ms", note_b});
    sec.figures.push_back(
        {dataset, kind + " timing, largest |error|, stance logic", "foot", b.max_abs_s * 1e3, 0.0, "ms", note_b});
  }
}

/// A treadmill recording (Y up, X the direction of travel, as OpenSim's TRC and the RBDS C3D are): the belt is the
/// cart's motion, its speed the reference.
void treadmill(real_data::Section& sec, const std::string& dataset, const drivers::MarkerFile& f,
               const std::vector<std::string>& left, const std::vector<std::string>& right, double margin_m,
               double belt_mps, const std::string& belt_note) {
  // Y up, X the direction of travel: roll +90 deg makes Z up.
  const Eigen::Matrix3d to_cart = Eigen::AngleAxisd(0.5 * kPiD, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const FootRun r = runFoot(f, to_cart, footConfigFor(f, to_cart, left, right, margin_m));
  const Speeds s = meanSpeeds(r);
  const std::string note = belt_note + "; filter and smoothed: distance over time from the filter's start (" +
                           pct(s.from_s) + " s) to the end (" + pct(s.to_s) + " s), raw: over the whole file";
  sec.figures.push_back({dataset, "belt speed, raw (Eq. 1-2)", "foot_raw", s.raw_mps, belt_mps, "m/s", note});
  sec.figures.push_back({dataset, "belt speed, live filter", "foot", s.filtered_mps, belt_mps, "m/s", note});
  sec.figures.push_back({dataset, "belt speed, smoothed", "foot_smoothed", s.smoothed_mps, belt_mps, "m/s", note});
}

void stillCart(real_data::Section& sec, const std::string& dataset, const drivers::MarkerFile& f,
               const std::vector<std::string>& left, const std::vector<std::string>& right) {
  std::vector<std::string> all = left;
  all.insert(all.end(), right.begin(), right.end());
  const Eigen::Matrix3d to_cart = alignWalkWithX(f, Eigen::Matrix3d::Identity(), all);
  const FootRun r = runFoot(f, to_cart, footConfigFor(f, to_cart, left, right, kC3dStanceMarginM));
  const std::string note = "cart still (overground walk in a fixed lab frame), subject walked " + pct(r.walked_m) +
                           " m; % of that distance: raw " + pct(100 * r.raw_m.back() / r.walked_m) + ", filter " +
                           pct(100 * r.filtered_m.back() / r.walked_m) +
                           (r.smoothed_m.empty() ? "" : ", smoothed " + pct(100 * r.smoothed_m.back() / r.walked_m));
  sec.figures.push_back({dataset, "apparent cart motion, raw (Eq. 1-2)", "foot_raw", r.raw_m.back(), 0.0, "m", note});
  sec.figures.push_back({dataset, "apparent cart motion, live filter", "foot", r.filtered_m.back(), 0.0, "m", note});
  if (!r.smoothed_m.empty()) {
    sec.figures.push_back(
        {dataset, "apparent cart motion, smoothed", "foot_smoothed", r.smoothed_m.back(), 0.0, "m", note});
  }
  addEventFigures(sec, dataset, r, f, left, right);
}

}  // namespace

real_data::Section footOnRealFeet(const std::string& data_dir) {
  namespace fs = std::filesystem;
  real_data::Section sec;
  sec.title = "Foot-referenced method on real feet";
  // Treadmill walking and running (the TRCs are reference only: read from the data folder, never copied).
  struct TreadmillFile {
    std::string path;
    std::vector<std::string> left, right;
    double margin_m, belt_mps;
    std::string belt_note;
  };
  const std::vector<TreadmillFile> treadmills{
      {"trc/subject01_walk1_treadmill_walk.trc",
       {"L.Heel", "L.Midfoot.Sup", "L.Midfoot.Lat", "L.Toe.Tip"},
       {"R.Heel", "R.Midfoot.Sup", "R.Midfoot.Lat", "R.Toe.Tip"},
       kTrcStanceMarginM,
       kTreadmillBeltMps,
       "belt speed measured independently from the stance feet (MANIFEST.md)"},
      {"trc/rajagopal_run_treadmill.trc",
       {"LCAL", "LTOE", "LMT5"},
       {"RCAL", "RTOE", "RMT5"},
       kTrcStanceMarginM,
       kRunningBeltMps,
       "running with flight phases; belt about 3.8 m/s from the stance feet, good to about 2 % (MANIFEST.md)"},
      {"c3d/fukuchi_RBDS001_run_treadmill_3p5.c3d",
       {"L.Heel.Bottom", "L.Heel.Lateral", "L.Heel.Top", "L.MT1", "L.MT5"},
       {"R.Heel.Bottom", "R.Heel.Lateral", "R.Heel.Top", "R.MT1", "R.MT5"},
       kC3dStanceMarginM,
       kHeldOutRunningBeltMps,
       "running at 150 Hz; the belt's nominal 3.5 m/s (RBDS T35), a held-out check nothing was fitted to"},
  };
  for (const TreadmillFile& t : treadmills) {
    const fs::path path = fs::path(data_dir) / t.path;
    if (!fs::exists(path)) {
      sec.skipped.push_back(t.path + ": absent from " + data_dir);
      continue;
    }
    try {
      const bool trc = path.extension() == ".trc";
      const drivers::MarkerFile f = trc ? drivers::readTrc(path.string()) : drivers::readC3d(path.string());
      treadmill(sec, t.path, f, t.left, t.right, t.margin_m, t.belt_mps, t.belt_note);
    } catch (const std::exception& e) {
      sec.skipped.push_back(t.path + ": unreadable (" + e.what() + ")");
    }
  }
  // Overground walks (C3D, MIT and Apache-2.0).
  const std::string qualisys = "c3d/Qualisys.c3d";
  if (!fs::exists(fs::path(data_dir) / qualisys)) {
    sec.skipped.push_back(qualisys + ": absent from " + data_dir);
  } else {
    try {
      const drivers::MarkerFile f = drivers::readC3d((fs::path(data_dir) / qualisys).string());
      stillCart(sec, qualisys, f, {"L_FCC", "L_FM1", "L_FM5"}, {"R_FCC", "R_FM1", "R_FM5"});
    } catch (const std::exception& e) {
      sec.skipped.push_back(qualisys + ": unreadable (" + e.what() + ")");
    }
  }
  const std::string walk = "c3d/walk.c3d.zip";
  if (!fs::exists(fs::path(data_dir) / walk)) {
    sec.skipped.push_back(walk + ": absent from " + data_dir);
  } else {
    const fs::path tmp = fs::temp_directory_path() / ("mocart_walk_c3d_" + std::to_string(::getpid()));
    fs::create_directories(tmp);
    const std::string cmd = "unzip -o -q '" + (fs::path(data_dir) / walk).string() + "' walk.c3d -d '" + tmp.string() +
                            "' > /dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0 || !fs::exists(tmp / "walk.c3d")) {
      sec.skipped.push_back(walk + ": could not unzip (needs the unzip program)");
    } else {
      try {
        const drivers::MarkerFile f = drivers::readC3d((tmp / "walk.c3d").string());
        stillCart(sec, walk, f, {"LHEE", "LTOE"}, {"RHEE", "RTOE"});
      } catch (const std::exception& e) {
        sec.skipped.push_back(walk + ": unreadable (" + e.what() + ")");
      }
    }
    std::error_code ec;
    fs::remove_all(tmp, ec);
  }
  return sec;
}

}  // namespace mocart::tools::real_foot
