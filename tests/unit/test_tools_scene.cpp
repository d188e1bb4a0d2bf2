// mocart-scene's logic: the layout along a scenario's path written as scene.csv, survey.csv and a session file that
// loads with both (docs/scene.md).
#include "mocart/tools/scene.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace mocart;
namespace fs = std::filesystem;

namespace {
std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(ToolsScene, ParsesMisplace) {
  const auto m = tools::scene::parseMisplace("FID_03_A:0.3,-0.1");
  EXPECT_EQ(m.label, "FID_03_A");
  EXPECT_EQ(m.by_m, Eigen::Vector3d(0.3, -0.1, 0.0));
  EXPECT_EQ(tools::scene::parseMisplace("FID_01_B:0,0,0.2").by_m.z(), 0.2);
  for (const char* bad : {"FID_03_A", ":0.3,0", "FID_03_A:0.3", "FID_03_A:0.3,x", "FID_03_A:1,2,3,4", "A:1,2m"}) {
    try {
      tools::scene::parseMisplace(bad);
      ADD_FAILURE() << "no error for " << bad;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), "--misplace") << bad;
    }
  }
}

TEST(ToolsScene, WritesSceneSurveyAndASessionFileThatLoadsThem) {
  const fs::path dir = fs::temp_directory_path() / "mocart_tools_scene_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path base = dir / "base.yaml";
  std::ofstream(base) << "sim:\n  gyro:\n    rate_hz: 200\nfiducials:\n  gate_sigma: 4\n";
  tools::scene::Request r;
  r.scenario = "rectangle_cw";
  r.layout.spacing_m = 20.0;
  r.layout.misplaced = {{"FID_03_A", {0.3, 0.0, 0.0}}};
  r.base_config = base.string();
  r.out_dir = (dir / "out").string();
  const auto l = tools::scene::write(r);
  ASSERT_EQ(l.locations.size(), 6u);  // the 110.3 m loop every 20 m (test_scene.cpp: SceneLayout)
  const auto scene = parseSurvey(slurp(dir / "out" / "scene.csv"));
  const auto survey = parseSurvey(slurp(dir / "out" / "survey.csv"));
  EXPECT_EQ(scene.size(), 24u);
  EXPECT_EQ(survey.size(), 18u);
  // The session file: the base's keys and the two files, relative to it.
  const SessionConfig c = loadSessionConfig((dir / "out" / "session.yaml").string());
  EXPECT_DOUBLE_EQ(c.sim.gyro.rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(c.estimator.fiducials.gate_sigma, 4.0);
  ASSERT_EQ(c.sim.scene.markers.size(), 24u);
  ASSERT_EQ(c.estimator.fiducials.markers.size(), 18u);
  for (size_t i = 0; i < scene.size(); ++i) {
    EXPECT_EQ(c.sim.scene.markers[i].label, scene[i].label);
    EXPECT_NEAR((c.sim.scene.markers[i].world_m - l.scene[i].world_m).norm(), 0.0, 1e-6);
  }
  // Without a base: only the two keys.
  r.base_config.clear();
  r.out_dir = (dir / "bare").string();
  tools::scene::write(r);
  const SessionConfig bare = loadSessionConfig((dir / "bare" / "session.yaml").string());
  EXPECT_EQ(bare.sim.scene.markers.size(), 24u);
  EXPECT_DOUBLE_EQ(bare.sim.gyro.rate_hz, SessionConfig{}.sim.gyro.rate_hz);
  // A bad misplaced label is a command-line error naming the options.
  r.layout.misplaced = {{"FID_99_A", {0.3, 0.0, 0.0}}};
  EXPECT_THROW(tools::scene::write(r), ConfigError);
  fs::remove_all(dir);
}
