// The simulated scene's layout: fiducial locations along a path, each a cluster of three surveyed markers and one
// unsurveyed check marker, and their survey (true positions plus a survey error). Pure: the tool mocart-scene
// writes the files (docs/scene.md).
#pragma once

#include "mocart/core/fixed_markers.hpp"
#include "mocart/sim/path.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace mocart::sim {

/// A fiducial marker whose true position is moved after the survey (a "knocked" fiducial): the survey is not.
struct MisplacedMarker {
  std::string label;                               ///< a FID_kk_A/B/C label of the layout
  Eigen::Vector3d by_m = Eigen::Vector3d::Zero();  ///< world m
};

struct SceneLayoutOptions {
  /// Distance along the path between locations, m; 0: location 01 only (one stationary object at the start).
  double spacing_m = 20.0;
  double first_m = 2.5;          ///< arc length of location 01, m (in view while the cart stands at the start)
  double offset_m = 0.6;         ///< lateral offset of a cluster's first marker from the path, m (positive: left)
  double leg_m = 0.15;           ///< a cluster is a right triangle A (corner), B (along the path), C (away from it), m
  double still_offset_m = 0.25;  ///< STILL_kk: this much further from the path than A, m
  double height_m = 0.01;        ///< every marker's z (on the floor), m
  double survey_sd_m = 0.001;    ///< s.d. of the survey error per horizontal axis, m (z is surveyed exactly)
  uint64_t seed = 1;             ///< the survey error's random stream
  std::vector<MisplacedMarker> misplaced;
};

struct SceneLocation {
  int number = 0;                                  ///< 1, 2, ... (labels FID_kk_*, STILL_kk)
  double arc_m = 0.0;                              ///< arc length along the path, m
  Eigen::Vector2d at_m = Eigen::Vector2d::Zero();  ///< the path point, world m
};

struct SceneLayout {
  std::vector<SceneLocation> locations;
  std::vector<FixedMarker> scene;   ///< true positions of every marker (sim.scene.markers_file)
  std::vector<FixedMarker> survey;  ///< the FID_ markers as surveyed (fiducials.survey_file)
};

/// Locations at arc length first_m, first_m + spacing_m, ... up to the path's end; on a closed path none within
/// spacing_m / 2 (forward, around the loop) of location 01. Location 01 is always placed (beyond a path shorter than
/// first_m the path continues straight). Throws std::invalid_argument for a bad option (negative spacing or s.d.,
/// a misplaced label that is not a fiducial of the layout).
SceneLayout layoutScene(const Path& path, const SceneLayoutOptions& o);

/// The labels of location k: "FID_kk_A", "FID_kk_B", "FID_kk_C", "STILL_kk" (kk: two digits or more).
std::string fiducialLabel(int location, char corner);
std::string stillLabel(int location);

}  // namespace mocart::sim
