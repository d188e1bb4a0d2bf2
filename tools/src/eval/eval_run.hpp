// mocart-eval's flow: every log read and evaluated (evaluation.hpp), its notes collected (skipped channels,
// damage, no poses), the trajectory plots chosen per session kind and direction, the report written (report.hpp);
// summary() is what mocart-eval prints.
#pragma once

#include "mocart/analysis/evaluation.hpp"
#include "mocart/reporting/report.hpp"

#include <functional>
#include <string>
#include <vector>

namespace mocart::tools::eval {

struct Request {
  std::vector<std::string> logs;  ///< protocol logs (aggregated, compared with the paper)
  std::vector<std::string> live;  ///< logs of live sessions (reported apart)
  /// The protocol's sessions processed with a calibrated session file: a column beside the paper's table.
  std::vector<std::string> calibrated;
  std::string calibration;    ///< what the calibration was made from (one sentence for the report)
  std::string report_dir;     ///< "" = no report files
  std::string real_data_dir;  ///< "" = no real-data section; else a folder laid out as ../shared/data
  std::string title = "mocart evaluation";
  int max_plots = 2;  ///< trajectory plots per session kind and direction (protocol logs; live: 1)
  mocart::eval::EvalOptions options;
  /// Called after each log is evaluated with the logs done and the logs in all (live + protocol + calibrated):
  /// for a progress line (mocart/progress.hpp).
  std::function<void(int done, int total)> on_progress;
  /// The gait section: every log with world markers is read again for them (gait_report.hpp); false skips it.
  bool gait = true;
  /// The vibration section: every log's stationary markers (vibration_report.hpp); false skips it.
  bool vibration = true;
  mocart::eval::vibration::Options vibration_options;
};

/// Evaluates every log; with report_dir, writes report.md, summary.json and the PNG plots there.
/// mocart::InputError if a log cannot be read.
mocart::eval::ReportInput run(const Request& req);
/// The live sessions' errors per method and the paper-vs-mocart table (protocol logs), as printed on stdout.
std::string summary(const mocart::eval::ReportInput& in);

}  // namespace mocart::tools::eval
