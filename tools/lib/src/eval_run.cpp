#include "mocart/tools/eval_run.hpp"

#include "mocart/tools/real_foot.hpp"
#include "mocart/tools/real_odom.hpp"
#include "plots.hpp"
#include "real_data_report.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

namespace mocart::tools::eval {
namespace {

using mocart::eval::SessionData;
using mocart::eval::SessionResult;

void addNotes(const std::string& path, const SessionData& d, const SessionResult& r, std::vector<std::string>& notes) {
  for (const auto& [ch, n] : d.unknown_channels)
    notes.push_back(path + ": " + std::to_string(n) + " messages on unknown channel " + ch + " skipped");
  if (d.undecodable) notes.push_back(path + ": " + std::to_string(d.undecodable) + " undecodable messages skipped");
  if (!d.damage.empty()) notes.push_back(path + ": " + d.damage);
  if (!r.note.empty()) notes.push_back(path + ": " + r.note);
  if (d.poses.empty()) notes.push_back(path + ": no CART_POSE_* messages (run mocart-offline on it first?)");
}

/// The plots of one session: named after its kind and direction, at most max per kind.
void plotSession(const SessionData& d, const SessionResult& r, bool is_live, const Request& req,
                 std::map<std::string, int>& plotted, std::vector<std::string>& plots) {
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
  if (d.truth.empty()) return;
  mocart::eval::plotDistanceError(d, req.report_dir + "/distance_error_" + stem + ".png", t + ": distance error");
  plots.push_back("distance_error_" + stem + ".png");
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
  mocart::eval::writeMarkdown(in, dir + "/report.md");
  mocart::eval::writeJson(in, dir + "/summary.json");
  spdlog::info("report written to {}/report.md and {}/summary.json", dir, dir);
}

}  // namespace

mocart::eval::ReportInput run(const Request& req) {
  mocart::eval::ReportInput in;
  in.title = req.title;
  if (!req.report_dir.empty()) std::filesystem::create_directories(req.report_dir);
  std::map<std::string, int> plotted;
  auto process = [&](const std::string& path, bool is_live) {
    const SessionData d = mocart::eval::readSession(path);
    SessionResult r = mocart::eval::evaluate(d, req.options);
    addNotes(path, d, r, in.notes);
    if (!req.report_dir.empty()) plotSession(d, r, is_live, req, plotted, in.plots);
    (is_live ? in.live : in.protocol).push_back(std::move(r));
  };
  for (const auto& l : req.live) process(l, true);
  for (const auto& l : req.logs) process(l, false);
  for (const auto& l : req.calibrated) {
    const SessionData d = mocart::eval::readSession(l);
    SessionResult r = mocart::eval::evaluate(d, req.options);
    addNotes(l, d, r, in.notes);
    in.calibrated.push_back(std::move(r));
  }
  in.calibration = req.calibration;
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
  if (!in.real_data.empty())
    o += "\nreal data (" + in.real_data_dir + "):\n" + mocart::eval::realDataText(in.real_data);
  return o;
}

}  // namespace mocart::tools::eval
