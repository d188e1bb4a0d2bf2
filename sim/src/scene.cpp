#include "mocart/sim/scene.hpp"

#include "mocart/sim/rng.hpp"

#include <cmath>
#include <stdexcept>

namespace mocart::sim {

namespace {
constexpr uint64_t kStreamSurvey = 20;  // the survey error's stream (the simulation's streams are 1..10)

std::string number(int k) {
  const std::string n = std::to_string(k);
  return n.size() < 2 ? "0" + n : n;
}
}  // namespace

std::string fiducialLabel(int location, char corner) { return "FID_" + number(location) + "_" + corner; }
std::string stillLabel(int location) { return "STILL_" + number(location); }

SceneLayout layoutScene(const Path& path, const SceneLayoutOptions& o) {
  const auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(o.spacing_m) || o.spacing_m < 0) throw std::invalid_argument("scene spacing must be >= 0 m");
  if (!finite(o.survey_sd_m) || o.survey_sd_m < 0) throw std::invalid_argument("survey s.d. must be >= 0 m");
  if (!finite(o.first_m) || o.first_m < 0) throw std::invalid_argument("first location must be at >= 0 m");
  if (!finite(o.offset_m) || !finite(o.leg_m) || !finite(o.still_offset_m) || !finite(o.height_m)) {
    throw std::invalid_argument("scene layout offsets must be finite");
  }
  SceneLayout out;
  std::vector<double> arcs{o.first_m};
  if (o.spacing_m > 0) {
    const double L = path.length();
    for (double s = o.first_m + o.spacing_m; s <= L + 1e-9; s += o.spacing_m) {
      // Closed path: the distance on to location 01 around the loop must be at least half the spacing.
      if (path.closed() && L - s + o.first_m < 0.5 * o.spacing_m) break;
      arcs.push_back(s);
    }
  }
  Rng rng(o.seed, kStreamSurvey);
  for (size_t i = 0; i < arcs.size(); ++i) {
    SceneLocation loc;
    loc.number = static_cast<int>(i) + 1;
    loc.arc_m = arcs[i];
    const PathPoint p = path.at(arcs[i]);
    loc.at_m = {p.x_m, p.y_m};
    const Eigen::Vector2d along(std::cos(p.yaw_rad), std::sin(p.yaw_rad));
    const Eigen::Vector2d left(-along.y(), along.x());
    const Eigen::Vector2d a = loc.at_m + o.offset_m * left;
    const double away = o.offset_m >= 0 ? 1.0 : -1.0;  // C and STILL lie further from the path than A
    const Eigen::Vector2d xy[4] = {a, a + o.leg_m * along, a + away * o.leg_m * left,
                                   a + away * o.still_offset_m * left};
    const std::string labels[4] = {fiducialLabel(loc.number, 'A'), fiducialLabel(loc.number, 'B'),
                                   fiducialLabel(loc.number, 'C'), stillLabel(loc.number)};
    for (int j = 0; j < 4; ++j) {
      FixedMarker m{labels[j], Eigen::Vector3d(xy[j].x(), xy[j].y(), o.height_m)};
      if (j < 3) {
        FixedMarker s = m;
        s.world_m.x() += rng.normal(0.0, o.survey_sd_m);
        s.world_m.y() += rng.normal(0.0, o.survey_sd_m);
        out.survey.push_back(s);
      }
      out.scene.push_back(m);
    }
    out.locations.push_back(loc);
  }
  for (const MisplacedMarker& mm : o.misplaced) {
    bool found = false;
    for (FixedMarker& m : out.scene) {
      if (m.label == mm.label && m.label.rfind("FID_", 0) == 0) {
        m.world_m += mm.by_m;
        found = true;
      }
    }
    if (!found) throw std::invalid_argument("misplaced marker '" + mm.label + "' is not a fiducial of the scene");
  }
  return out;
}

}  // namespace mocart::sim
