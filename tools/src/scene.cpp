// mocart-scene: the simulated scene's world-fixed markers (fiducial clusters, unsurveyed check markers) along a
// scenario's path: DIR/scene.csv, DIR/survey.csv, DIR/session.yaml. Logic: mocart/tools/scene.hpp; docs/scene.md.
#include "mocart/tools/scene.hpp"
#include "mocart/cli.hpp"

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"mocart-scene: fiducial clusters and check markers along a simulated path (scene, survey, session)"};
  mocart::tools::scene::Request r;
  std::vector<std::string> misplace;
  app.add_option("--sim", r.scenario, "scenario name (rectangle_cw, rectangle_ccw, straight_<L>m, shuttle, file)");
  app.add_option("--path-file", r.path_file, "waypoints CSV for --sim file")->check(CLI::ExistingFile);
  app.add_option("--every", r.layout.spacing_m, "m between fiducial locations along the path (0: location 01 only)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--offset", r.layout.offset_m, "m from the path to a cluster, positive to the left");
  app.add_option("--seed", r.layout.seed, "seed of the survey error");
  app.add_option("--survey-sd", r.layout.survey_sd_m, "m, s.d. of the survey error per horizontal axis")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--misplace", misplace,
                 "LABEL:dx,dy[,dz]: move a fiducial's true position by this (m) after the survey; repeatable");
  app.add_option("--config", r.base_config, "base session file (YAML) the written session.yaml starts from")
      ->check(CLI::ExistingFile);
  app.add_option("-o,--out", r.out_dir, "output folder")->required();
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-scene");
  return mocart::guardedMain([&] {
    for (const auto& m : misplace) r.layout.misplaced.push_back(mocart::tools::scene::parseMisplace(m));
    const auto l = mocart::tools::scene::write(r);
    for (const auto& loc : l.locations) {
      std::printf("location %02d  s %8.2f m  path (%8.3f, %8.3f) m  %s/%s/%s  %s\n", loc.number, loc.arc_m,
                  loc.at_m.x(), loc.at_m.y(), mocart::sim::fiducialLabel(loc.number, 'A').c_str(),
                  mocart::sim::fiducialLabel(loc.number, 'B').c_str(),
                  mocart::sim::fiducialLabel(loc.number, 'C').c_str(), mocart::sim::stillLabel(loc.number).c_str());
    }
    for (const auto& m : r.layout.misplaced)
      std::printf("misplaced %s by (%.3f, %.3f, %.3f) m (survey unchanged)\n", m.label.c_str(), m.by_m.x(), m.by_m.y(),
                  m.by_m.z());
    std::printf("%zu locations, %zu markers (%zu surveyed): %s/scene.csv, survey.csv, session.yaml\n",
                l.locations.size(), l.scene.size(), l.survey.size(), r.out_dir.c_str());
    return mocart::kExitOk;
  });
}
