// mocart-simlog: writes a simulated session straight into an LCM log (no bus): the same bytes the drivers publish.
#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/sim_events.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <mocart/session_info_t.hpp>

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
  std::string like;
  app.add_option("--like", like,
                 "regenerate the simulation of a recorded session: scenario, seed and start from its SESSION_INFO")
      ->check(CLI::ExistingFile);
  app.add_option("-o,--out", out, "output log");
  app.add_flag("--info", info, "print the scenario's duration (s) and path length (m), write nothing");
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-simlog");
  return mocart::guardedMain([&] {
    if (!like.empty()) {
      mocart::LogReader r(like);
      mocart::LogEvent ev;
      bool found = false;
      while (!found && r.next(ev)) {
        if (ev.channel != mocart::channels::kSessionInfo) continue;
        if (auto m = mocart::decode<mocart::session_info_t>(ev.data.data(), ev.data.size())) {
          scenario = m->scenario;
          seed = static_cast<uint64_t>(m->seed);
          start_utime = m->start_utime;
          found = true;
        }
      }
      if (!found) {
        spdlog::error("{}: no SESSION_INFO (not a simulated session)", like);
        return 2;
      }
    }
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
  });
}
