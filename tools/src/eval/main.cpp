// mocart-eval: the paper's metrics (Eq. 6-8) from logs; a markdown report, a JSON summary and PNG plots.
// Logic: eval_run.hpp.
#include "eval_run.hpp"
#include "mocart/cli.hpp"
#include "mocart/config.hpp"
#include "mocart/progress.hpp"
#include "mocart/reporting/report_figures.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"mocart-eval: accuracy of every method from logs (against ground truth or a known path)"};
  mocart::tools::eval::Request req;
  app.add_option("logs", req.logs, "protocol logs (aggregated and compared with the paper)");
  app.add_option("--live", req.live, "a log of a live session (reported apart; repeat for more)")
      ->allow_extra_args(false);
  app.add_option("--calibrated", req.calibrated,
                 "the protocol's logs again, processed with a calibrated session file (a column beside the paper's; "
                 "takes every log that follows)");
  app.add_option("--calibration-note", req.calibration, "what the calibration was made from (for the report)");
  app.add_option("--report", req.report_dir, "write report.md, summary.json and PNG plots into this folder");
  app.add_option("--title", req.title, "report title");
  app.add_option("--plots", req.max_plots, "trajectory plots per session kind and direction (protocol logs)");
  app.add_flag("--closed", req.options.force_closed, "the path is closed (start = end): for real logs without truth");
  app.add_option("--straight-length", req.options.straight_length_m, "known straight distance, m (no ground truth)");
  app.add_option("--real-data", req.real_data_dir,
                 "a folder laid out as ../shared/data: add the real-data section (treadmill, C3D walks, MBot square)")
      ->check(CLI::ExistingDirectory);
  std::string index_dir;
  app.add_option("--index-figures", index_dir,
                 "only link every PNG under this report folder from its report.md and rewrite its Figures index "
                 "(after more was added to the folder)")
      ->check(CLI::ExistingDirectory);
  bool no_gait = false;
  app.add_flag("--no-gait", no_gait, "no gait section (it reads every log with world markers a second time)");
  bool no_vibration = false;
  app.add_flag("--no-vibration", no_vibration, "no vibration section (stationary markers' high-passed s.d.)");
  app.add_option("--stationary", req.vibration_options.stationary,
                 "regex of the stationary markers' labels for the vibration section (docs/vibration.md)")
      ->capture_default_str();
  app.add_option("--vibration-cutoff", req.vibration_options.cutoff_hz, "the vibration high-pass cut-off, Hz")
      ->capture_default_str();
  app.add_option("--vibration-order", req.vibration_options.order, "the vibration high-pass order (per pass)")
      ->capture_default_str();
  MOCART_PARSE(app, argc, argv);
  req.vibration = !no_vibration;
  req.gait = !no_gait;
  mocart::setupLogging("mocart-eval");
  return mocart::guardedMain([&] {
    if (!index_dir.empty()) {
      const int n = mocart::tools::report_figures::indexReport(index_dir);
      spdlog::info("{}/report.md: {} figures indexed", index_dir, n);
      return mocart::kExitOk;
    }
    if (req.logs.empty() && req.live.empty() && req.real_data_dir.empty())
      throw mocart::ConfigError("command line", "logs", "no logs given");
    mocart::Progress progress("eval", 0, "logs");
    req.on_progress = [&](int done, int total) {
      progress.setTotal(total);
      progress.update(done);
    };
    const auto in = mocart::tools::eval::run(req);
    progress.finish();
    std::fputs(mocart::tools::eval::summary(in).c_str(), stdout);
    for (const auto& n : in.notes) spdlog::warn("{}", n);
    return mocart::kExitOk;
  });
}
