// mocart-eval: the paper's metrics (Eq. 6-8) from logs; a markdown report, a JSON summary and PNG plots.
#include "evaluation.hpp"
#include "plots.hpp"
#include "report.hpp"

#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"mocart-eval: accuracy of every method from logs (against ground truth or a known path)"};
  std::vector<std::string> logs, live;
  std::string report_dir, title = "mocart evaluation";
  int max_plots = 2;
  mocart::eval::EvalOptions opt;
  app.add_option("logs", logs, "protocol logs (aggregated and compared with the paper)")->check(CLI::ExistingFile);
  app.add_option("--live", live, "a log of a live session (reported apart; repeat for more)")
      ->check(CLI::ExistingFile)
      ->allow_extra_args(false);
  app.add_option("--report", report_dir, "write report.md, summary.json and PNG plots into this folder");
  app.add_option("--title", title, "report title");
  app.add_option("--plots", max_plots, "trajectory plots per session kind and direction (protocol logs)");
  app.add_flag("--closed", opt.force_closed, "the path is closed (start = end): for real logs without ground truth");
  app.add_option("--straight-length", opt.straight_length_m, "known straight distance, m (real logs without truth)");
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-eval");
  if (logs.empty() && live.empty()) {
    spdlog::error("no logs given");
    return 2;
  }
  try {
    mocart::eval::ReportInput in;
    in.title = title;
    if (!report_dir.empty()) std::filesystem::create_directories(report_dir);
    std::map<std::string, int> plotted;
    auto process = [&](const std::string& path, bool is_live) {
      const auto d = mocart::eval::readSession(path);
      auto r = mocart::eval::evaluate(d, opt);
      for (const auto& [ch, n] : d.unknown_channels) {
        in.notes.push_back(path + ": " + std::to_string(n) + " messages on unknown channel " + ch + " skipped");
      }
      if (d.undecodable)
        in.notes.push_back(path + ": " + std::to_string(d.undecodable) + " undecodable messages skipped");
      if (!d.damage.empty()) in.notes.push_back(path + ": " + d.damage);
      if (!r.note.empty()) in.notes.push_back(path + ": " + r.note);
      if (d.poses.empty()) in.notes.push_back(path + ": no CART_POSE_* messages (run mocart-offline on it first?)");
      const std::string key = (is_live ? "live_" : "") + r.kind +
                              (r.direction > 0   ? "_cw"
                               : r.direction < 0 ? "_ccw"
                                                 : "");
      if (!report_dir.empty() && plotted[key] < (is_live ? 1 : max_plots)) {
        const std::string stem = key + "_" + std::to_string(plotted[key]++);
        const std::string t = (is_live ? "live: " : "") + r.scenario + " seed " + std::to_string(r.seed);
        mocart::eval::plotTrajectory(d, report_dir + "/trajectory_" + stem + ".png", t + ": trajectories");
        in.plots.push_back("trajectory_" + stem + ".png");
        if (!d.truth.empty()) {
          mocart::eval::plotDistanceError(d, report_dir + "/distance_error_" + stem + ".png", t + ": distance error");
          in.plots.push_back("distance_error_" + stem + ".png");
        }
      }
      (is_live ? in.live : in.protocol).push_back(std::move(r));
    };
    for (const auto& l : live) process(l, true);
    for (const auto& l : logs) process(l, false);
    const auto groups = mocart::eval::aggregate(in.protocol);
    if (!report_dir.empty()) {
      std::vector<mocart::eval::SessionResult> closed;
      for (const auto& r : in.protocol) {
        if (r.kind == "closed") closed.push_back(r);
      }
      if (!closed.empty()) {
        mocart::eval::plotReturnErrors(closed, report_dir + "/return_errors.png");
        in.plots.insert(in.plots.begin(), "return_errors.png");
      }
      mocart::eval::writeMarkdown(in, report_dir + "/report.md");
      mocart::eval::writeJson(in, report_dir + "/summary.json");
      spdlog::info("report written to {}/report.md and {}/summary.json", report_dir, report_dir);
    }
    for (const auto& r : in.live) {
      std::cout << "live session " << r.scenario << " (" << r.log_path << "):\n";
      for (const auto& m : r.methods) {
        if (!m.valid || !(std::isfinite(m.forward_err_pct) || std::isfinite(m.return_err_pct))) continue;
        std::printf("  %-9s forward err %7.2f %%  return err %6.2f %%  heading err %6.2f deg\n",
                    mocart::methodName(m.method), m.forward_err_pct, m.return_err_pct, m.heading_err_deg);
      }
    }
    if (!in.protocol.empty()) std::cout << "\n" << mocart::eval::paperTable(groups);
    for (const auto& n : in.notes) spdlog::warn("{}", n);
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
