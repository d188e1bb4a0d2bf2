// mocart-export LOG -o DIR: a session log (best: mocart-offline's smoothed output) out as C3D and TRC (every marker
// in the world frame, gait events in the C3D), and CSV and TUM trajectories of every method and of ground truth.
// Logic: mocart/io/export.hpp.
#include "mocart/io/export.hpp"
#include "mocart/cli.hpp"
#include "mocart/config.hpp"
#include "mocart/progress.hpp"

#include <cstdio>

int main(int argc, char** argv) {
  namespace ex = mocart::tools::exporter;
  CLI::App app{"mocart-export: a session's world-frame markers (C3D, TRC) and trajectories (CSV, TUM)"};
  std::string log, formats = "c3d,trc,csv,tum", markers = "auto", up = "z", config_path;
  ex::Options opt;
  bool no_events = false;
  app.add_option("log", log, "LCM log (a recorded session, or better mocart-offline's smoothed output)")->required();
  app.add_option("-o,--out", opt.out_dir, "output folder (created)")->required();
  app.add_option("--formats", formats, "comma-separated: c3d, trc, csv, tum (default all)");
  app.add_option("--markers", markers,
                 "which world-frame markers: smoothed (MARKERS_WORLD_SMOOTHED), live (MARKERS_WORLD), auto (smoothed "
                 "if the log has them, else live; default)");
  app.add_option("--up", up,
                 "TRC vertical axis: z (the world frame, default) or y (OpenSim: X forward, Y up, Z right)");
  app.add_option("--config", config_path, "session config (YAML): the feet's marker labels (estimator.foot)")
      ->check(CLI::ExistingFile);
  app.add_flag("--no-events", no_events, "no gait events (C3D EVENT group, events.csv)");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-export");
  return mocart::guardedMain([&] {
    opt.formats = ex::parseFormats(formats);
    opt.markers = ex::parseMarkerSource(markers);
    opt.trc_up = ex::parseUp(up);
    opt.events = !no_events;
    const auto cfg = mocart::loadSessionConfig(config_path);
    opt.left_foot = cfg.estimator.foot.left_markers;
    opt.right_foot = cfg.estimator.foot.right_markers;
    mocart::Progress progress("export", 0, "stages");
    opt.on_progress = [&](int done, int total) {
      progress.setTotal(total);
      progress.update(done);
    };
    const ex::Summary s = ex::run(log, opt);
    progress.finish();
    std::fprintf(stderr, "mocart-export: %s\n%s", log.c_str(), ex::render(s).c_str());
    return mocart::kExitOk;
  });
}
