// mocart-simlog: writes a simulated session straight into an LCM log (no bus): the same bytes the drivers publish.
#include "mocart/config.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/sim_events.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"mocart-simlog: write a simulated session (all sensors and ground truth) into an LCM event log"};
  std::string scenario = "rectangle_cw", config_path, out, path_file;
  uint64_t seed = 1;
  int64_t start_utime = 1700000000000000;
  app.add_option("--sim", scenario, "scenario name (rectangle_cw, rectangle_ccw, straight_<L>m, shuttle, file)");
  app.add_option("--seed", seed, "simulation seed");
  app.add_option("--start-utime", start_utime, "session start, us since epoch (fixed default: logs are reproducible)");
  app.add_option("--config", config_path, "session config (YAML)")->check(CLI::ExistingFile);
  app.add_option("--path-file", path_file, "waypoints CSV for --sim file")->check(CLI::ExistingFile);
  bool info = false;
  app.add_option("-o,--out", out, "output log");
  app.add_flag("--info", info, "print the scenario's duration (s) and path length (m), write nothing");
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-simlog");
  try {
    const auto session = mocart::loadSessionConfig(config_path);
    mocart::sim::Scenario sc(mocart::scenarioFor(scenario, session, path_file), seed, start_utime);
    if (info) {
      std::printf("duration_s %.3f\npath_length_m %.3f\n", sc.duration_s(), sc.path().length());
      return 0;
    }
    if (out.empty()) {
      spdlog::error("--out is required");
      return 2;
    }
    const auto events = mocart::simEvents(sc, mocart::kSimAll, 1.0);
    mocart::LogWriter w(out);
    for (const auto& e : events) w.write(e.utime, e.channel, e.bytes);
    w.close();
    spdlog::info("{}: {} seed {}: {} events, {:.1f} s, path {:.1f} m", out, scenario, seed, events.size(),
                 sc.duration_s(), sc.path().length());
    return 0;
  } catch (const mocart::ConfigError& e) {
    spdlog::error("bad configuration: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
