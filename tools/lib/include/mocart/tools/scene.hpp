// mocart-scene's logic: the simulated scene's world-fixed markers along a scenario's path (fiducial clusters and
// unsurveyed check markers, sim/scene.hpp) written as scene.csv (true positions), survey.csv (the fiducials as
// surveyed) and session.yaml (a base session file plus the two keys that name them). docs/scene.md.
#pragma once

#include "mocart/config.hpp"
#include "mocart/sim/scene.hpp"

#include <string>

namespace mocart::tools::scene {

struct Request {
  std::string scenario = "rectangle_cw";
  std::string path_file;    ///< waypoints CSV for the scenario "file"
  std::string base_config;  ///< session file to start from ("" = none: the two keys only)
  sim::SceneLayoutOptions layout;
  std::string out_dir;
};

/// "FID_03_A:0.3,0.0" (or with a third component, z) -> a misplaced marker. ConfigError naming --misplace.
sim::MisplacedMarker parseMisplace(const std::string& text);

/// The layout for the request's scenario path. ConfigError for a bad option.
sim::SceneLayout layout(const Request& r);

/// Writes out_dir/scene.csv, survey.csv and session.yaml (the base's keys, sim.scene.markers_file: scene.csv and
/// fiducials.survey_file: survey.csv); the written session file is read back (loadSessionConfig) as a check.
sim::SceneLayout write(const Request& r);

}  // namespace mocart::tools::scene
