// mocart-simlog: writes a simulated session straight into an LCM log (no bus): the same bytes the drivers publish.
// Logic: mocart/tools/simlog.hpp.
#include "mocart/tools/simlog.hpp"
#include "mocart/cli.hpp"
#include "mocart/progress.hpp"

#include <spdlog/spdlog.h>

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"mocart-simlog: write a simulated session (all sensors and ground truth) into an LCM event log"};
  mocart::tools::simlog::Request r;
  std::string config_path, out, like;
  bool info = false;
  app.add_option("--sim", r.scenario,
                 "scenario name (rectangle_cw, rectangle_ccw, straight_<L>m, shuttle, file; for mocart-calibrate: "
                 "square_<L>m_cw/ccw, still_<T>s)");
  app.add_option("--seed", r.seed, "simulation seed");
  app.add_option("--start-utime", r.start_utime, "session start, us since epoch (fixed default: reproducible logs)");
  app.add_option("--config", config_path, "session config (YAML)")->check(CLI::ExistingFile);
  app.add_option("--path-file", r.path_file, "waypoints CSV for --sim file")->check(CLI::ExistingFile);
  app.add_option("--like", like,
                 "regenerate the simulation of a recorded session: scenario, seed and start from "
                 "its SESSION_INFO");
  app.add_option("-o,--out", out, "output log");
  app.add_flag("--info", info, "print the scenario's duration (s) and path length (m), write nothing");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-simlog");
  return mocart::guardedMain([&] {
    if (!like.empty()) r = mocart::tools::simlog::like(like, r);
    const auto session = mocart::loadSessionConfig(config_path);
    if (info) {
      const auto w = mocart::tools::simlog::describe(r, session);
      std::printf("duration_s %.3f\npath_length_m %.3f\n", w.duration_s, w.path_length_m);
      return mocart::kExitOk;
    }
    if (out.empty()) throw mocart::ConfigError("command line", "--out", "required (or --info)");
    mocart::Progress progress("simlog", 0, "simulated s");
    const auto w = mocart::tools::simlog::write(r, session, out, [&](double done_s, double total_s) {
      progress.setTotal(total_s);
      progress.update(done_s);
    });
    progress.finish();
    spdlog::info("{}: {} seed {}: {} events, {:.1f} s, path {:.1f} m", out, r.scenario, r.seed, w.events, w.duration_s,
                 w.path_length_m);
    return mocart::kExitOk;
  });
}
