// mocart-estimator: subscribes to ENCODERS, GYRO, MOCAP; publishes CART_POSE_* and MARKERS_WORLD
// (docs/processes.md, Estimator). Logic: mocart/estimator_live.hpp.
#include "mocart/checkpoint_file.hpp"
#include "mocart/cli.hpp"
#include "mocart/config.hpp"
#include "mocart/estimator_live.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>

#include <cstdlib>

int main(int argc, char** argv) {
  CLI::App app{"mocart estimator: the paper's three localization methods at once, live on the bus"};
  std::string config_path, lcm_url;
  bool ack = false;
  app.add_flag("--ack", ack, "publish ESTIMATOR_ACK after every input (needed by mocart-playback --lockstep)");
  app.add_option("--config", config_path, "session config (YAML), see docs/config.md")->check(CLI::ExistingFile);
  app.add_option("--lcm-url", lcm_url, "LCM URL (default $LCM_DEFAULT_URL or LCM's default)");
  std::string checkpoint;
  app.add_option("--checkpoint", checkpoint,
                 "checkpoint file: resume the session after a crash, persist the state periodically "
                 "(default $MOCART_STATE_DIR/estimator.ckpt when that is set; none otherwise)");
  double speed = 1.0;
  app.add_option("--speed", speed,
                 "the inputs' time runs X times faster than the wall clock (simulated drivers run with --speed X): "
                 "estimator.reorder_window_s is stretched by X, so a method waits as long on the wall clock as at "
                 "the real rate")
      ->check(CLI::PositiveNumber);
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-estimator");
  mocart::installStopHandler();
  return mocart::guardedMain([&] {
    mocart::SessionConfig cfg = mocart::loadSessionConfig(config_path);
    cfg.estimator.reorder_window_s *= speed;
    auto bus = mocart::openBus(lcm_url.empty() ? cfg.lcm_url : lcm_url);
    mocart::LiveEstimator est(*bus, cfg.estimator, ack,
                              mocart::checkpointPath(checkpoint, std::getenv("MOCART_STATE_DIR")));
    spdlog::info("running (markers placed with the {} method; reorder window {} s of input time{})",
                 mocart::methodName(cfg.estimator.markers_method), cfg.estimator.reorder_window_s,
                 speed == 1.0 ? "" : fmt::format(", inputs at speed {}", speed));
    est.runUntilStopped();
    mocart::logCpuUsage();
    return mocart::kExitOk;
  });
}
