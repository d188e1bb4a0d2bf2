// mocart-offline: runs the estimator in-process over a log, as fast as it can, and writes a log of what it computed,
// naming its input (LOG_SOURCE; the readers of a session read both); --with-inputs copies the input in as well (any
// estimator channels already in it replaced).
// Logic: mocart/tools/offline.hpp.
#include "mocart/tools/offline.hpp"
#include "mocart/cli.hpp"
#include "mocart/config.hpp"
#include "mocart/logio.hpp"
#include "mocart/progress.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

int main(int argc, char** argv) {
  CLI::App app{"mocart-offline: the estimator over a log, no bus"};
  std::string in, out, config_path;
  mocart::tools::offline::Options opt;
  app.add_option("input", in, "input LCM log")->required();
  app.add_option("-o,--out", out, "output LCM log (the estimator's channels; readers take the input with it)")
      ->required();
  app.add_flag("--with-inputs", opt.with_inputs,
               "copy the input into the output too (a log that stands alone; about 1.5x the bytes)");
  app.add_option("--config", config_path, "session config (YAML)")->check(CLI::ExistingFile);
  app.add_flag("--keep-estimator-channels", opt.keep_estimator_channels,
               "keep CART_POSE_*/MARKERS_WORLD/ESTIMATOR_ACK already in the input");
  opt.threads = static_cast<int>(std::max(1u, std::min(2u, std::thread::hardware_concurrency())));
  app.add_option("-j,--threads", opt.threads,
                 "threads: with 2 or more, reading and decoding, the estimation and the output's writing side by "
                 "side, and the smoothers (the output is the same bytes with any; default: 2, or 1 on a single core)")
      ->check(CLI::Range(1, 64));
  bool no_smooth = false;
  app.add_flag("--no-smooth", no_smooth,
               "no whole-session (smoothed) poses at the end: only what the live estimator makes");
  MOCART_PARSE(app, argc, argv);
  opt.smooth = !no_smooth;
  opt.writer = "mocart-offline " MOCART_VERSION;
  mocart::setupLogging("mocart-offline");
  return mocart::guardedMain([&] {
    const auto cfg = mocart::loadSessionConfig(config_path);
    mocart::LogReader reader(in);
    // The output's writes overlap the estimation (most of a long session's time is the kernel copying it in).
    mocart::LogWriter::Options wo;
    wo.background = true;
    mocart::LogWriter writer(out, wo);
    const auto t0 = std::chrono::steady_clock::now();
    mocart::Progress progress("offline", 0, "MB read");
    opt.on_progress = [&](int64_t done, int64_t total) {
      progress.setTotal(static_cast<double>(total) / 1e6);
      progress.update(static_cast<double>(done) / 1e6);
    };
    const auto stats = mocart::tools::offline::run(reader, writer, cfg.estimator, opt);
    progress.finish();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    mocart::tools::offline::report(stats, in, out, secs);
    return mocart::kExitOk;
  });
}
