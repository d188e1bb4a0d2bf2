#include "eval_run.hpp"

#include "mocart/channels.hpp"
#include "mocart/core/loop_closure.hpp"
#include "mocart/io/session_log.hpp"
#include "mocart/reporting/closed_path_report.hpp"
#include "mocart/reporting/plots.hpp"
#include "mocart/reporting/real_data_report.hpp"
#include "mocart/reporting/report_figures.hpp"
#include "mocart/tools/eval_session.hpp"
#include "mocart/tools/gait_report.hpp"
#include "mocart/tools/real_foot.hpp"
#include "mocart/tools/real_odom.hpp"
#include "vibration_log.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <utility>

namespace mocart::tools::eval {
namespace {

using mocart::eval::SessionData;
using mocart::eval::SessionResult;

void addNotes(const std::string& path, const SessionData& d, const SessionResult& r, std::vector<std::string>& notes) {
  for (const auto& [ch, n] : d.unknown_channels)
    notes.push_back(path + ": " + std::to_string(n) + " messages on unknown channel " + ch + " skipped");
  if (d.undecodable) notes.push_back(path + ": " + std::to_string(d.undecodable) + " undecodable messages skipped");
  for (const std::string& j : d.junk) notes.push_back(path + ": " + j);
  if (!d.damage.empty()) notes.push_back(path + ": " + d.damage);
  if (!r.note.empty()) notes.push_back(path + ": " + r.note);
  if (d.poses.empty()) notes.push_back(path + ": no CART_POSE_* messages (run mocart-offline on it first?)");
}

/// The plots of one session: named after its kind and direction, at most max per kind.
void plotSession(const SessionData& d, const SessionResult& r, bool is_live, const Request& req,
                 std::map<std::string, int>& plotted, std::vector<std::string>& plots,
                 std::map<std::string, std::string>& captions) {
  const std::string dir = r.direction > 0 ? "_cw" : r.direction < 0 ? "_ccw" : "";
  const std::string key = (is_live ? "live_" : "") + r.kind + dir;
  if (plotted[key] >= (is_live ? 1 : req.max_plots)) return;
  const std::string stem = key + "_" + std::to_string(plotted[key]++);
  const std::string t = (is_live ? "live: " : "") + r.scenario + " seed " + std::to_string(r.seed);
  if (r.has_truth && !r.truth_has_heading) {
    // A reference without heading (GPS): each path drawn as it was scored, rotated about the start onto it.
    SessionData rotated = d;
    for (const auto& m : r.methods) {
      if (!m.valid) rotated.poses.erase(m.method);  // nothing scored: nothing to rotate by
      if (!std::isfinite(m.rotation_deg) || !rotated.poses.count(m.method)) continue;
      const double a = m.rotation_deg * 3.14159265358979323846 / 180.0, c = std::cos(a), sn = std::sin(a);
      for (CartPose& p : rotated.poses[m.method]) {
        const double x = p.x_m, y = p.y_m;
        p.x_m = c * x - sn * y, p.y_m = sn * x + c * y, p.yaw_rad += a;
      }
    }
    mocart::eval::plotTrajectory(rotated, req.report_dir + "/trajectory_" + stem + ".png",
                                 t + ": trajectories, rotated onto the reference");
  } else {
    mocart::eval::plotTrajectory(d, req.report_dir + "/trajectory_" + stem + ".png", t + ": trajectories");
  }
  plots.push_back("trajectory_" + stem + ".png");
  captions[plots.back()] = t + ": every method's trajectory" + (d.truth.empty() ? "" : " against ground truth");
  if (d.truth.empty()) return;
  mocart::eval::plotDistanceError(d, req.report_dir + "/distance_error_" + stem + ".png", t + ": distance error");
  plots.push_back("distance_error_" + stem + ".png");
  captions[plots.back()] = t + ": distance error of every method over time";
}

/// The gait of one log (its world markers, GROUND_TRUTH's footfalls); the CSV into the report folder. nullopt if the
/// log has no world markers.
std::optional<gait_report::SessionGait> gaitOf(const std::string& path, const Request& req,
                                               std::vector<std::string>& notes) {
  session_log::ReadOptions ro;
  ro.mocap = false;
  const session_log::SessionLog s = session_log::read(path, ro);
  if (s.markers_world.empty() && s.markers_world_smoothed.empty()) return std::nullopt;
  for (const char* c : {channels::kMarkersWorld, channels::kMarkersWorldSmoothed, channels::kMarkersWorldPoints,
                        channels::kMarkersWorldSmoothedPoints}) {
    const auto j = s.skipped.find(c);
    const std::string line = j == s.skipped.end() ? "" : session_log::describeJunk(j->second, s.first_timestamp_us);
    if (!line.empty()) notes.push_back(path + ": " + c + ": " + line + ", skipped (gait)");
  }
  std::string name = std::filesystem::path(path).filename().string();
  if (name.size() > 7 && name.compare(name.size() - 7, 7, ".lcmlog") == 0) name.resize(name.size() - 7);
  gait_report::SessionGait g = gait_report::analyse(name, s.markers_world_smoothed, s.markers_world, s.truth);
  if (g.strides.empty())
    notes.push_back(path + ": world markers but no strides detected (feet labelled as FootConfig's?)");
  if (!req.report_dir.empty()) gait_report::writeCsv(g, req.report_dir + "/gait_" + name + ".csv");
  return g;
}

/// The gait section: the table and plots of the first live session with strides and of the first protocol one, one
/// line per session (live and protocol), the CSVs.
std::string gaitSection(const std::vector<gait_report::SessionGait>& live,
                        const std::vector<gait_report::SessionGait>& protocol, const std::string& dir,
                        std::vector<std::string>& plots) {
  if (live.empty() && protocol.empty()) return "";
  std::vector<std::pair<std::string, const gait_report::SessionGait*>> shown;
  for (const auto& [what, v] : {std::pair{"live session", &live}, std::pair{"protocol session", &protocol}}) {
    for (const auto& g : *v) {
      if (!g.strides.empty()) {
        shown.push_back({what, &g});
        break;
      }
    }
  }
  std::string o =
      "## Gait\n\nGait events from the world-frame foot markers (MARKERS_WORLD_SMOOTHED, else MARKERS_WORLD) by the "
      "foot velocity algorithm on the forefoot (docs/gait.md); strides by the standard (walkway) definitions; the "
      "truth from the simulation's own footfalls (GROUND_TRUTH's stance flags and exact markers) where the log has "
      "it. The tables are the first live session's and the first protocol session's (one 112 m loop of the "
      "protocol); every session has a line below and a CSV.\n\n";
  for (const auto& [what, g] : shown) {
    o += "### " + g->session + " (" + what + ")\n\n" + gait_report::tableMarkdown(*g) + "\n";
    if (!dir.empty()) {
      const std::string a = "gait_stride_length_" + g->session + ".png";
      const std::string b = "gait_speed_" + g->session + ".png";
      mocart::eval::plotGaitVsDistance(g->strides, g->truth, &gait::Stride::stride_length_m, "stride length (m)",
                                       dir + "/" + a, g->session + ": stride length");
      mocart::eval::plotGaitVsDistance(g->strides, g->truth, &gait::Stride::speed_mps, "speed (m/s)", dir + "/" + b,
                                       g->session + ": stride speed");
      o += "![" + g->session + ": stride length against distance walked, estimated and true](" + a + ")\n\n![" +
           g->session + ": stride speed against distance walked, estimated and true](" + b + ")\n\n";
      plots.push_back(a);
      plots.push_back(b);
    }
  }
  std::vector<gait_report::SessionGait> all = live;
  all.insert(all.end(), protocol.begin(), protocol.end());
  o += "### Every session\n\n" + gait_report::sessionsMarkdown(all) + "\n";
  if (!dir.empty()) {
    o += "One row per stride, every metric (and the truth's strides, `source` truth): ";
    for (size_t i = 0; i < all.size(); ++i)
      o += (i ? ", " : "") + std::string("[gait_") + all[i].session + ".csv](gait_" + all[i].session + ".csv)";
    o += ".\n";
  }
  return o;
}

/// The vibration measurement of one log, kept when it has stationary markers (its spectrum PNG is linked in the
/// section itself).
void addVibration(const std::string& path, const Request& req, mocart::eval::ReportInput& in) {
  auto v = mocart::eval::vibration::analyseLog(path, req.vibration_options, req.report_dir);
  if (v.markers.empty()) return;
  if (!v.spectrum_png.empty()) in.captions[v.spectrum_png] = v.session + ": stationary markers' position spectrum";
  in.vibration.push_back(std::move(v));
}

void writeReport(mocart::eval::ReportInput& in, const std::string& dir) {
  std::vector<SessionResult> closed;
  for (const auto& r : in.protocol) {
    if (r.kind == "closed") closed.push_back(r);
  }
  if (!closed.empty()) {
    mocart::eval::plotReturnErrors(closed, dir + "/return_errors.png");
    in.plots.insert(in.plots.begin(), "return_errors.png");
  }
  for (const auto& p : in.plots) {
    if (!in.captions.count(p)) in.captions[p] = report_figures::captionFor(p);
  }
  mocart::eval::writeMarkdown(in, dir + "/report.md");
  // Every PNG of the folder linked (those the main job put there too, e.g. mocart-calibrate's Allan deviation),
  // and the "Figures" index at the top.
  const int figures = report_figures::indexReport(dir, in.captions);
  spdlog::info("report: {} figures indexed", figures);
  mocart::eval::writeJson(in, dir + "/summary.json");
  spdlog::info("report written to {}/report.md and {}/summary.json", dir, dir);
}

}  // namespace

mocart::eval::ReportInput run(const Request& req) {
  mocart::eval::ReportInput in;
  in.title = req.title;
  if (!req.report_dir.empty()) std::filesystem::create_directories(req.report_dir);
  std::map<std::string, int> plotted;
  const int total = static_cast<int>(req.live.size() + req.logs.size() + req.calibrated.size());
  int done = 0;
  auto step = [&] {
    if (req.on_progress) req.on_progress(++done, total);
  };
  std::vector<gait_report::SessionGait> gait_live, gait_protocol;
  mocart::eval::ClosedPathReport closed_paths;  // the protocol's and the calibrated closed sessions
  auto process = [&](const std::string& path, bool is_live) {
    const SessionData d = mocart::eval::readSession(path);
    SessionResult r = mocart::eval::evaluate(d, req.options);
    addNotes(path, d, r, in.notes);
    if (!is_live) closed_paths.add(d, r, false, req.report_dir);
    if (!req.report_dir.empty()) plotSession(d, r, is_live, req, plotted, in.plots, in.captions);
    (is_live ? in.live : in.protocol).push_back(std::move(r));
    if (req.gait) {
      if (auto g = gaitOf(path, req, in.notes)) (is_live ? gait_live : gait_protocol).push_back(std::move(*g));
    }
    if (req.vibration) addVibration(path, req, in);
    step();
  };
  for (const auto& l : req.live) process(l, true);
  for (const auto& l : req.logs) process(l, false);
  std::vector<std::string> gait_plots;  // linked in the gait section itself
  in.gait_markdown = gaitSection(gait_live, gait_protocol, req.report_dir, gait_plots);
  gait_live.insert(gait_live.end(), gait_protocol.begin(), gait_protocol.end());
  in.gait_text = gait_report::sessionsText(gait_live);

  for (const auto& l : req.calibrated) {
    const SessionData d = mocart::eval::readSession(l);
    SessionResult r = mocart::eval::evaluate(d, req.options);
    addNotes(l, d, r, in.notes);
    closed_paths.add(d, r, true, req.report_dir);
    in.calibrated.push_back(std::move(r));
    step();
  }
  in.calibration = req.calibration;
  in.closed_path_markdown = closed_paths.markdown();
  in.closed_path_text = closed_paths.text();
  in.closed_path_json = closed_paths.empty() ? "" : closed_paths.json();
  for (const auto& [png, caption] : closed_paths.figures()) in.captions[png] = caption;
  if (!req.real_data_dir.empty()) {
    in.real_data_dir = req.real_data_dir;
    in.real_data = {real_foot::footOnRealFeet(req.real_data_dir), real_odom::odometryOnRealRobots(req.real_data_dir)};
  }
  if (!req.report_dir.empty()) writeReport(in, req.report_dir);
  return in;
}

namespace {
/// One session's figures per method: Eq. 6-8 and, against GROUND_TRUTH, the position error along the path.
std::string sessionLines(const std::string& what, const SessionResult& r) {
  std::string o = what + " " + r.scenario + " (" + r.log_path + "):\n";
  if (r.has_truth && !r.truth_has_heading) {
    o += "  (the reference has no heading: each path rotated about the start onto it, poses interpolated to it)\n";
  }
  for (const auto& m : r.methods) {
    char b[320];
    if (!m.valid && r.has_truth) {
      std::snprintf(b, sizeof(b), "  %-14s no valid pose in the session (nothing to score)\n", methodName(m.method));
      o += b;
      continue;
    }
    if (!m.valid ||
        !(std::isfinite(m.forward_err_pct) || std::isfinite(m.return_err_pct) || std::isfinite(m.rms_position_err_m)))
      continue;
    std::snprintf(b, sizeof(b),
                  "  %-14s forward err %7.2f %%  return err %6.2f %%  heading err %6.2f deg  position err RMS %.4f m, "
                  "end %.4f m (%lld pairs)",
                  methodName(m.method), m.forward_err_pct, m.return_err_pct, m.heading_err_deg, m.rms_position_err_m,
                  m.end_point_err_m, static_cast<long long>(m.aligned_pairs));
    o += b;
    if (endConstrained(m.method)) o += ", end constrained to the start (Eq. 7-8 not figures)";
    if (std::isfinite(m.rotation_deg)) {
      std::snprintf(b, sizeof(b), ", rotated %+.2f deg", m.rotation_deg);
      o += b;
    }
    o += "\n";
  }
  return o;
}
}  // namespace

std::string summary(const mocart::eval::ReportInput& in) {
  std::string o;
  for (const auto& r : in.live) o += sessionLines("live session", r);
  // One protocol log alone: its own figures too (the tables below aggregate).
  if (in.protocol.size() == 1) o += sessionLines("session", in.protocol.front());
  if (!in.protocol.empty() && in.calibrated.empty())
    o += "\n" + mocart::eval::paperTable(mocart::eval::aggregate(in.protocol));
  if (!in.protocol.empty() && !in.calibrated.empty())
    o += "\n" +
         mocart::eval::calibratedTable(mocart::eval::aggregate(in.protocol), mocart::eval::aggregate(in.calibrated));
  if (!in.protocol.empty())
    o +=
        "\n" + mocart::eval::targetsTable(mocart::eval::aggregate(in.protocol), mocart::eval::aggregate(in.calibrated));
  const std::string consistency = mocart::eval::consistencyTable(in.protocol, "nominal", false) +
                                  mocart::eval::consistencyTable(in.calibrated, "calibrated", false) +
                                  mocart::eval::consistencyTable(in.live, "live", false);
  if (!consistency.empty()) o += "\nconsistency of the covariances against ground truth:\n" + consistency;
  if (!in.closed_path_text.empty())
    o += "\nclosed paths, position error along the path before -> after the end constraint:\n" + in.closed_path_text;
  if (!in.gait_text.empty()) o += "\ngait (mean of both feet):\n" + in.gait_text;
  if (!in.vibration.empty()) o += "\n" + mocart::eval::vibration::text(in.vibration);
  if (!in.real_data.empty())
    o += "\nreal data (" + in.real_data_dir + "):\n" + mocart::eval::realDataText(in.real_data);
  return o;
}

}  // namespace mocart::tools::eval
