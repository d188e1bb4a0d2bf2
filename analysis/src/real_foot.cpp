#include "mocart/analysis/real_foot.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

namespace mocart::tools::real_foot {

namespace {

constexpr double kNaNd = std::numeric_limits<double>::quiet_NaN();
constexpr double kPiD = 3.14159265358979323846;

/// Indices of these labels in the file (missing labels are left out).
std::vector<size_t> labelIndices(const MarkerFrames& f, const std::vector<std::string>& labels) {
  std::vector<size_t> out;
  for (const std::string& l : labels) {
    const auto it = std::find(f.labels.begin(), f.labels.end(), l);
    if (it != f.labels.end()) out.push_back(static_cast<size_t>(it - f.labels.begin()));
  }
  return out;
}

/// Mean position of the markers seen in frame k, NaN if none.
Eigen::Vector3d meanOf(const MarkerFrames& f, size_t k, const std::vector<size_t>& idx) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (size_t i : idx) {
    if (f.frames_m[k][i].allFinite()) sum += f.frames_m[k][i], ++n;
  }
  return n > 0 ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Constant(kNaNd);
}

/// The feet's overall displacement (file frame): mean foot position, first to last frame where any is seen.
Eigen::Vector3d walkDisplacement(const MarkerFrames& f, const std::vector<size_t>& idx) {
  Eigen::Vector3d first = Eigen::Vector3d::Constant(kNaNd), last = first;
  for (size_t k = 0; k < f.frames_m.size(); ++k) {
    const Eigen::Vector3d m = meanOf(f, k, idx);
    if (!m.allFinite()) continue;
    if (!first.allFinite()) first = m;
    last = m;
  }
  return last - first;
}

bool isLeft(const StoredEvent& e) {
  return e.context.empty() ? (!e.label.empty() && e.label[0] == 'L') : e.context == "Left";
}
bool isHeelStrike(const StoredEvent& e) {
  return e.label.find("Strike") != std::string::npos || e.label.find("HS") != std::string::npos;
}
bool isToeOff(const StoredEvent& e) {
  return e.label.find("Off") != std::string::npos || e.label.find("TO") != std::string::npos;
}

/// Three significant digits (printf's %.3g).
std::string pct(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 3);
  return std::string(buf, r.ptr);
}

/// An event's nearest detection (best, s: detection minus event) counted when within window_s; sum: of |best|.
void tally(EventTiming& t, double& sum, double best, double window_s) {
  if (std::abs(best) > window_s) return;
  ++t.matched;
  sum += std::abs(best);
  t.max_abs_s = std::max(t.max_abs_s, std::abs(best));
}

std::vector<std::string> bothFeet(const std::vector<std::string>& left, const std::vector<std::string>& right) {
  std::vector<std::string> all = left;
  all.insert(all.end(), right.begin(), right.end());
  return all;
}

}  // namespace

FootConfig footConfigFor(const MarkerFrames& f, const Eigen::Matrix3d& to_cart, const std::vector<std::string>& left,
                         const std::vector<std::string>& right, double margin_m) {
  FootConfig c;
  c.left_markers = left;
  c.right_markers = right;
  const std::vector<std::string> all = bothFeet(left, right);
  double floor = std::numeric_limits<double>::infinity();
  for (const auto& fr : f.frames_m) {
    for (size_t i : labelIndices(f, all)) {
      if (fr[i].allFinite()) floor = std::min(floor, (to_cart * fr[i]).z());
    }
  }
  if (std::isfinite(floor)) c.stance_max_height_m = std::max(1e-3, floor + margin_m);
  return c;
}

Eigen::Matrix3d alignWalkWithX(const MarkerFrames& f, const Eigen::Matrix3d& up_to_z,
                               const std::vector<std::string>& foot_labels) {
  const Eigen::Vector3d d = up_to_z * walkDisplacement(f, labelIndices(f, foot_labels));
  if (!d.allFinite() || d.head<2>().norm() < 1e-6) return up_to_z;
  const double yaw = std::atan2(d.y(), d.x());
  return Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * up_to_z;
}

FootRun runFoot(const MarkerFrames& f, const Eigen::Matrix3d& to_cart, const FootConfig& c) {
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
  r.walked_m = walkDisplacement(f, labelIndices(f, bothFeet(c.left_markers, c.right_markers))).norm();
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

EventTiming scoreEvents(const FootRun& r, const std::vector<StoredEvent>& events, bool heel_strike, double window_s) {
  EventTiming t;
  double sum = 0;
  for (const StoredEvent& e : events) {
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
    tally(t, sum, best, window_s);
  }
  if (t.matched > 0) t.mean_abs_s = sum / t.matched;
  return t;
}

EventTiming scoreGaitEvents(const std::vector<gait::GaitEvent>& detected, const std::vector<StoredEvent>& events,
                            bool heel_strike, double first_s, double last_s, double window_s) {
  EventTiming t;
  double sum = 0;
  const gait::EventKind kind = heel_strike ? gait::EventKind::kFootStrike : gait::EventKind::kFootOff;
  for (const StoredEvent& e : events) {
    if (heel_strike ? !isHeelStrike(e) : !isToeOff(e)) continue;
    if (e.time_s < first_s || e.time_s > last_s) continue;  // only events inside the recording can be detected
    ++t.events;
    const Foot foot = isLeft(e) ? Foot::kLeft : Foot::kRight;
    double best = std::numeric_limits<double>::infinity();
    for (const gait::GaitEvent& d : detected) {
      const double dt = static_cast<double>(d.time_us) * 1e-6 - e.time_s;
      if (d.foot == foot && d.kind == kind && std::abs(dt) < std::abs(best)) best = dt;
    }
    tally(t, sum, best, window_s);
  }
  if (t.matched > 0) t.mean_abs_s = sum / t.matched;
  return t;
}

std::vector<gait::GaitFrame> gaitFrames(const MarkerFrames& f, const Eigen::Matrix3d& to_world) {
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
void addEventFigures(real_data::Section& sec, const std::string& dataset, const FootRun& r, const MarkerFrames& f,
                     const std::vector<StoredEvent>& events, const std::vector<std::string>& left,
                     const std::vector<std::string>& right) {
  const std::vector<gait::GaitEvent> detected =
      gait::detectEvents(gaitFrames(f, Eigen::Matrix3d::Identity()), gait::FootLabels{left, right});
  const double first = f.times_s.empty() ? 0.0 : f.times_s.front(), last = f.times_s.empty() ? 0.0 : f.times_s.back();
  for (bool hs : {true, false}) {
    const std::string kind = hs ? "foot strike" : "foot off";
    const EventTiming a = scoreGaitEvents(detected, events, hs, first, last);
    const std::string note_a = std::to_string(a.matched) + " of " + std::to_string(a.events) +
                               " stored events matched within 0.25 s; detection: the foot velocity algorithm "
                               "(analysis/gait.hpp, defaults)";
    sec.figures.push_back({dataset, kind + " timing, mean |error|", "gait", a.mean_abs_s * 1e3, 0.0, "ms", note_a});
    sec.figures.push_back({dataset, kind + " timing, largest |error|", "gait", a.max_abs_s * 1e3, 0.0, "ms", note_a});
    const EventTiming b = scoreEvents(r, events, hs);
    const std::string note_b = std::to_string(b.matched) + " of " + std::to_string(b.events) +
                               " stored events matched within 0.25 s; detection (before the gait detector): the "
                               "foot's lowest marker crossing stance_max_height_m (lowest foot marker + 1.5 cm)";
    sec.figures.push_back(
        {dataset, kind + " timing, mean |error|, stance logic", "foot", b.mean_abs_s * 1e3, 0.0, "ms", note_b});
    sec.figures.push_back(
        {dataset, kind + " timing, largest |error|, stance logic", "foot", b.max_abs_s * 1e3, 0.0, "ms", note_b});
  }
}

}  // namespace

void treadmillFigures(real_data::Section& sec, const std::string& dataset, const MarkerFrames& f,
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

void stillCartFigures(real_data::Section& sec, const std::string& dataset, const MarkerFrames& f,
                      const std::vector<StoredEvent>& events, const std::vector<std::string>& left,
                      const std::vector<std::string>& right, double margin_m) {
  const Eigen::Matrix3d to_cart = alignWalkWithX(f, Eigen::Matrix3d::Identity(), bothFeet(left, right));
  const FootRun r = runFoot(f, to_cart, footConfigFor(f, to_cart, left, right, margin_m));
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
  addEventFigures(sec, dataset, r, f, events, left, right);
}

}  // namespace mocart::tools::real_foot
