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
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-estimator");
  mocart::installStopHandler();
  return mocart::guardedMain([&] {
    const mocart::SessionConfig cfg = mocart::loadSessionConfig(config_path);
    auto bus = mocart::openBus(lcm_url.empty() ? cfg.lcm_url : lcm_url);
    mocart::LiveEstimator est(*bus, cfg.estimator, ack,
                              mocart::checkpointPath(checkpoint, std::getenv("MOCART_STATE_DIR")));
    spdlog::info("running (markers placed with the {} method)", mocart::methodName(cfg.estimator.markers_method));
    est.runUntilStopped();
    mocart::logCpuUsage();
    return mocart::kExitOk;
  });
}
