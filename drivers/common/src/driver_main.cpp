#include "mocart/drivers/driver_main.hpp"

#include "mocart/cli.hpp"
#include "mocart/config.hpp"
#include "mocart/drivers/backend.hpp"
#include "mocart/drivers/source.hpp"
#include "mocart/process.hpp"
#include "mocart/session.hpp"
#include "mocart/sim_events.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cmath>
#include <memory>

namespace mocart::drivers {

namespace {
struct KindInfo {
  const char* process;
  const char* what;
  unsigned sensors;
};
KindInfo info(DriverKind k) {
  switch (k) {
    case DriverKind::kEncoders: return {"mocart-encoders", "wheel encoders", kSimEncoders};
    case DriverKind::kGyro: return {"mocart-gyro", "yaw gyro", kSimGyro};
    case DriverKind::kMocap: return {"mocart-mocap", "motion capture", kSimMocap};
  }
  return {"?", "?", 0};
}
/// Publishes every message of a paced source; STATUS as it goes; "finished" at the end.
void publishAll(Source& source, lcm::LCM& bus, StatusReporter& status, const SimSource* sim = nullptr) {
  status.setState("running");
  status.tick(true);
  Outgoing out;
  while (source.next(out)) {
    if (sim && sim->skipped() > 0) status.set("skipped_while_down", sim->skipped());
    ++status.in();
    if (bus.publish(out.channel, out.bytes.data(), static_cast<unsigned>(out.bytes.size())) == 0) {
      ++status.out();
    } else {
      ++status.errors();
      status.set("publish_failures", status.errors());
    }
    status.tick();
  }
  status.setState(stopRequested() ? "stopping" : "finished");
  status.tick(true);
}

/// The command line.
struct DriverArgs {
  std::string scenario, config_path, lcm_url, path_file;
  uint64_t seed = 1;
  double speed = 1.0;
  int64_t start_utime = 0;
  std::string session_source;
  bool truth = false;
  DeviceOverrides dev;
};

void addOptions(CLI::App& app, DriverKind kind, DriverArgs& a) {
  app.add_option("--sim", a.scenario,
                 "simulated source: scenario name (rectangle_cw, rectangle_ccw, straight_20m, shuttle, file)");
  app.add_option("--seed", a.seed, "simulation seed (same seed, same data bit for bit)");
  app.add_option("--speed", a.speed, "simulated seconds per wall-clock second")->check(CLI::PositiveNumber);
  app.add_option("--start-utime", a.start_utime,
                 "session start on the wall clock, us since epoch (the launcher gives all drivers the same; default "
                 "the next full second)");
  app.add_option("--session", a.session_source,
                 "`bus`: take the start from the cart's session (CART_SESSION, docs/cart.md); restarted mid-session, "
                 "rejoin it and skip what was due while down")
      ->check(CLI::IsMember({"bus"}))
      ->excludes("--start-utime");
  app.add_option("--config", a.config_path, "session config (YAML), see docs/config.md")->check(CLI::ExistingFile);
  app.add_option("--path-file", a.path_file, "waypoints CSV (x_m,y_m) for --sim file")->check(CLI::ExistingFile);
  app.add_option("--lcm-url", a.lcm_url, "LCM URL (default $LCM_DEFAULT_URL or LCM's default)");
  app.add_option("--device", a.dev.device,
                 "device backend (overrides drivers.<sensor> in the config): serial device, file, or host:port");
  app.add_option("--baud", a.dev.baud, "serial baud (overrides the config)");
  app.add_flag("--raw", a.dev.raw, "raw capture: also publish the received bytes on RAW_<SENSOR>");
  if (kind == DriverKind::kMocap) {
    app.add_flag("--truth,!--no-truth", a.truth,
                 "also publish GROUND_TRUTH and SESSION_INFO (simulation only; default on)");
  }
}

/// A real device: the backend of this driver's folder, from drivers.<sensor> in the config.
int runRealDevice(const KindInfo& ki, const SessionConfig& session, const DriverArgs& a) {
  Backend b = makeBackend(session, a.dev);
  auto bus = openBus(a.lcm_url.empty() ? session.lcm_url : a.lcm_url);
  StatusReporter status(bus.get(), ki.process);
  if (b.messages) {
    spdlog::info("{}", b.messages->describe());
    publishAll(*b.messages, *bus, status);
  } else {
    spdlog::info("device {}{}", b.source->describe(), b.raw_channel.empty() ? "" : ", raw capture on " + b.raw_channel);
    runDevice(*b.source, *b.decoder, *bus, status, b.raw_channel);
    status.setState("stopping");
    status.tick(true);
  }
  spdlog::info("stopped ({})", status.summary());
  logCpuUsage();
  return 0;
}

/// The simulated sensor of scenario a.scenario, published as it is made.
int runSimulated(const KindInfo& ki, const SessionConfig& session, const DriverArgs& a) {
  const sim::ScenarioConfig sc_cfg = scenarioFor(a.scenario, session, a.path_file);
  auto bus = openBus(a.lcm_url.empty() ? session.lcm_url : a.lcm_url);
  int64_t start_utime = a.start_utime;
  bool rejoined = false;
  if (!a.session_source.empty()) {
    const auto cart_session = joinSession(*bus, 30.0);
    if (!cart_session) return 0;  // stopped while waiting
    start_utime = cart_session->start_utime;
    rejoined = cart_session->rejoined;
  }
  if (start_utime == 0) start_utime = (wallUtime() / 1000000 + 1) * 1000000;
  sim::Scenario sc(sc_cfg, a.seed, start_utime);
  unsigned sensors = ki.sensors | (a.truth ? kSimTruth : 0u);
  // The session is made as it is published (flat memory, no wait before the start, however long it is).
  auto stream = std::make_shared<SimEventStream>(sc, sensors, a.speed);
  SimSource source([stream](SimEvent& ev) { return stream->next(ev); }, start_utime, a.speed,
                   "simulated " + std::string(ki.what) + " (" + a.scenario + ", seed " + std::to_string(a.seed) + ")",
                   rejoined);
  StatusReporter status(bus.get(), ki.process);
  spdlog::info("{}: {:.1f} s simulated at speed {}", source.describe(), sc.duration_s(), a.speed);
  publishAll(source, *bus, status, &source);
  spdlog::info("{} ({})", stopRequested() ? "stopped" : "finished", status.summary());
  logCpuUsage();
  return 0;
}

}  // namespace

int driverMain(DriverKind kind, int argc, char** argv) {
  const KindInfo ki = info(kind);
  CLI::App app{std::string("mocart ") + ki.what + " driver: publishes its sensor on the LCM bus"};
  DriverArgs a;
  a.truth = kind == DriverKind::kMocap;
  addOptions(app, kind, a);
  MOCART_PARSE(app, argc, argv);

  setupLogging(ki.process);
  installStopHandler();
  return guardedMain([&] {
    const SessionConfig session = loadSessionConfig(a.config_path);
    return a.scenario.empty() ? runRealDevice(ki, session, a) : runSimulated(ki, session, a);
  });
}

}  // namespace mocart::drivers
