#include "mocart/tools/scene.hpp"

#include "mocart/config_table.hpp"
#include "mocart/process.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace mocart::tools::scene {

sim::MisplacedMarker parseMisplace(const std::string& text) {
  const auto bad = [&] {
    return ConfigError("(command line)", "--misplace",
                       "expected LABEL:dx,dy[,dz] in m (e.g. FID_03_A:0.3,0.0), got '" + text + "'");
  };
  const size_t colon = text.find(':');
  if (colon == std::string::npos || colon == 0) throw bad();
  sim::MisplacedMarker m;
  m.label = text.substr(0, colon);
  std::vector<double> v;
  std::stringstream ss(text.substr(colon + 1));
  for (std::string f; std::getline(ss, f, ',');) {
    try {
      size_t used = 0;
      v.push_back(std::stod(f, &used));
      if (used != f.size() || !std::isfinite(v.back())) throw bad();
    } catch (const std::logic_error&) {
      throw bad();
    }
  }
  if (v.size() != 2 && v.size() != 3) throw bad();
  m.by_m = Eigen::Vector3d(v[0], v[1], v.size() == 3 ? v[2] : 0.0);
  return m;
}

sim::SceneLayout layout(const Request& r) {
  const SessionConfig session = loadSessionConfig(r.base_config);
  sim::ScenarioConfig cfg = scenarioFor(r.scenario, session, r.path_file);
  cfg.scene = {};  // the path only: the base's own scene does not matter here
  const sim::Scenario sc(cfg, 1, 0);
  try {
    return sim::layoutScene(sc.path(), r.layout);
  } catch (const std::invalid_argument& e) {
    const bool misplaced = std::string(e.what()).rfind("misplaced", 0) == 0;
    throw ConfigError("(command line)", misplaced ? "--misplace" : "--every/--offset/--survey-sd", e.what());
  }
}

sim::SceneLayout write(const Request& r) {
  if (r.out_dir.empty()) throw ConfigError("(command line)", "-o", "required: the output folder");
  const sim::SceneLayout l = layout(r);
  YAML::Node doc;
  if (!r.base_config.empty()) {
    try {
      doc = YAML::LoadFile(r.base_config);
    } catch (const YAML::Exception& e) {
      throw ConfigError(r.base_config, "(file)", std::string("cannot read: ") + e.what());
    }
    if (doc.IsNull()) doc = YAML::Node(YAML::NodeType::Map);
  }
  config::setNode(doc, "sim.scene.markers_file", YAML::Node("scene.csv"));
  config::setNode(doc, "fiducials.survey_file", YAML::Node("survey.csv"));
  std::error_code ec;
  std::filesystem::create_directories(r.out_dir, ec);
  const std::string dir = r.out_dir + "/";
  const auto save = [&](const std::string& name, const std::string& text) {
    std::ofstream f(dir + name);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + dir + name);
  };
  save("scene.csv", formatSurvey(l.scene));
  save("survey.csv", formatSurvey(l.survey));
  save("session.yaml", config::emit(doc, {"Written by mocart-scene --sim " + r.scenario + " (docs/scene.md)" +
                                          (r.base_config.empty() ? std::string() : "; based on " + r.base_config)}));
  loadSessionConfig(dir + "session.yaml");  // the check: it reads back (ConfigError otherwise)
  return l;
}

}  // namespace mocart::tools::scene
