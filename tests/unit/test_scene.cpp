// The simulated scene: world-fixed markers seen by the mocap inside the cameras' view, shaking with the
// same vibration as the subject's markers, drawn from their own random stream (the subject's data stay bit for bit
// as without a scene); the survey file's parser; the layout generator (docs/scene.md).
#include "mocart/config.hpp"
#include "mocart/core/fixed_markers.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/sim/scenario.hpp"
#include "mocart/sim/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

using namespace mocart;
using namespace mocart::sim;

namespace {
constexpr size_t kSubject = 7;  // L_HEEL .. PELVIS: the scene's markers follow them (ids 7 ..)

// A scene of markers every spacing_m along a straight path, offset_m to the left.
ScenarioConfig straightWithScene(double length_m, double spacing_m) {
  ScenarioConfig c = namedScenario("straight_" + std::to_string(static_cast<int>(length_m)) + "m");
  SceneLayoutOptions o;
  o.spacing_m = spacing_m;
  c.scene.markers = layoutScene(Path::straight(length_m), o).scene;
  return c;
}

// The truth sample at each mocap frame's time (both run at 100 Hz on the same ticks by default).
std::map<int64_t, TruthSample> truthByTime(const Scenario& s) {
  std::map<int64_t, TruthSample> out;
  for (auto& t : s.truth()) out.emplace(t.time_us, std::move(t));
  return out;
}

double sd(const std::vector<double>& v) {
  double m = 0, q = 0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  for (double x : v) q += (x - m) * (x - m);
  return std::sqrt(q / static_cast<double>(v.size() - 1));
}

std::string expectInvalid(const std::string& text) {
  try {
    parseSurvey(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return "";
}
}  // namespace

TEST(SimScene, MarkersAreSeenOnlyInsideTheView) {
  ScenarioConfig c = namedScenario("straight_20m");
  c.scene.markers = {{"AHEAD", {10.0, 0.6, 0.01}},    // passes through the view as the cart drives by
                     {"WIDE", {10.0, 1.6, 0.01}},     // |y| beyond view.half_width_m (1.5 m): never seen
                     {"HIGH", {10.0, 0.0, 2.6}},      // above view.max_z_m (2.5 m): never seen
                     {"BEHIND", {-1.0, 0.0, 0.01}}};  // behind the start: never seen
  const Scenario s(c, 3, 0);
  const auto truth = truthByTime(s);
  const MocapView& view = c.scene.view;
  int in_view = 0, seen_in_view = 0;
  for (const MocapFrame& f : s.mocap()) {
    ASSERT_EQ(f.markers.size(), kSubject + 4);
    const TruthSample& t = truth.at(f.time_us);
    for (size_t j = 0; j < 4; ++j) {
      const Marker& mk = f.markers[kSubject + j];
      ASSERT_EQ(mk.label, c.scene.markers[j].label);
      ASSERT_EQ(mk.id, static_cast<int32_t>(kSubject + j));
      const bool inside = view.contains(worldToCart(t.x_m, t.y_m, t.yaw_rad, c.scene.markers[j].world_m));
      ASSERT_TRUE(!mk.visible || inside) << mk.label << " seen outside the view at " << f.time_us;
      in_view += inside;
      seen_in_view += inside && mk.visible;
    }
  }
  // AHEAD is in view while the cart is 5.0 .. 9.6 m along (the view is 0.4 .. 5 m ahead): about 4 s at 1.25 m/s.
  EXPECT_GT(in_view, 300);
  // Lost only in single-marker dropouts: 0.3 /s of 0.08 s mean length hide about 2.4 % of the frames.
  EXPECT_GT(static_cast<double>(seen_in_view) / in_view, 0.9);
  EXPECT_LT(seen_in_view, in_view);  // some dropouts do happen
}

TEST(SimScene, SharesTheSubjectsVibrationFrameByFrame) {
  const ScenarioConfig c = straightWithScene(40, 2.0);
  const Scenario s(c, 5, 0);
  const auto truth = truthByTime(s);
  std::vector<double> scene_err, diff;
  for (const MocapFrame& f : s.mocap()) {
    const TruthSample& t = truth.at(f.time_us);
    if (std::abs(t.speed_mps) < c.mocap.vibration_ref_speed_mps * 0.95) continue;  // full vibration only
    const Marker& pelvis = f.markers[kSubject - 1];
    if (!pelvis.visible) continue;
    const Eigen::Vector3d e_pelvis = pelvis.p_m - worldToCart(t.x_m, t.y_m, t.yaw_rad, t.markers[kSubject - 1].p_m);
    for (size_t j = 0; j < c.scene.markers.size(); ++j) {
      const Marker& mk = f.markers[kSubject + j];
      if (!mk.visible) continue;
      const Eigen::Vector3d e = mk.p_m - worldToCart(t.x_m, t.y_m, t.yaw_rad, c.scene.markers[j].world_m);
      scene_err.push_back(e.x());
      diff.push_back(e.x() - e_pelvis.x());
    }
  }
  ASSERT_GT(diff.size(), 1000u);
  const double vib = s.config().mocap.vibration_sd_m, noise = s.config().mocap.still_noise_m;
  // Alone, a scene marker shakes with the cart's vibration (2.27 mm s.d. at full speed) ...
  EXPECT_NEAR(sd(scene_err), vib, 0.3 * vib);
  // ... but relative to a subject marker in the same frame only the two markers' independent noise is left.
  EXPECT_NEAR(sd(diff), std::sqrt(2.0) * noise, 0.1 * std::sqrt(2.0) * noise);
}

TEST(SimScene, StillCartSeesLocationOneWithStillNoiseOnly) {
  // The first 5 s stand still: location 01 (2.5 m ahead) is in view and moves only by the still noise.
  const ScenarioConfig c = straightWithScene(20, 0.0);
  ASSERT_EQ(c.scene.markers.size(), 4u);
  const Scenario s(c, 2, 0);
  std::vector<double> x;
  int frames = 0;
  for (const MocapFrame& f : s.mocap()) {
    if (f.time_us >= 4'500'000) break;
    ++frames;
    for (size_t j = 0; j < 4; ++j) {
      if (f.markers[kSubject + j].visible)
        x.push_back(f.markers[kSubject + j].p_m.x() - c.scene.markers[j].world_m.x());
    }
  }
  EXPECT_GT(x.size(), 4u * frames * 9 / 10);  // seen in (nearly) every frame
  const double noise = c.mocap.still_noise_m;
  EXPECT_NEAR(sd(x), noise, 0.1 * noise);
}

TEST(SimScene, DeterministicAndSeeded) {
  const ScenarioConfig c = straightWithScene(20, 5.0);
  const auto a = Scenario(c, 4, 0).mocap(), b = Scenario(c, 4, 0).mocap(), d = Scenario(c, 9, 0).mocap();
  ASSERT_EQ(a.size(), b.size());
  bool differs = false;
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t k = kSubject; k < a[i].markers.size(); ++k) {
      ASSERT_EQ(a[i].markers[k].visible, b[i].markers[k].visible);
      if (!a[i].markers[k].visible) continue;
      ASSERT_EQ(a[i].markers[k].p_m, b[i].markers[k].p_m);  // bit for bit
      ASSERT_EQ(a[i].markers[k].residual_m, b[i].markers[k].residual_m);
      if (i < d.size() && d[i].markers[k].visible) differs = differs || a[i].markers[k].p_m != d[i].markers[k].p_m;
    }
  }
  EXPECT_TRUE(differs);
}

TEST(SimScene, LeavesTheSubjectEncodersGyroAndTruthBitIdentical) {
  const ScenarioConfig without = namedScenario("rectangle_cw");
  ScenarioConfig with = without;
  SceneLayoutOptions o;
  o.spacing_m = 10.0;
  with.scene.markers = layoutScene(Scenario(without, 1, 0).path(), o).scene;
  ASSERT_GT(with.scene.markers.size(), 30u);
  const Scenario a(without, 11, 1700000000000000), b(with, 11, 1700000000000000);
  const auto ea = a.encoders(), eb = b.encoders();
  ASSERT_EQ(ea.size(), eb.size());
  for (size_t i = 0; i < ea.size(); ++i) {
    ASSERT_EQ(ea[i].time_us, eb[i].time_us);
    ASSERT_EQ(ea[i].left_count, eb[i].left_count);
    ASSERT_EQ(ea[i].right_count, eb[i].right_count);
  }
  const auto ga = a.gyro(), gb = b.gyro();
  ASSERT_EQ(ga.size(), gb.size());
  for (size_t i = 0; i < ga.size(); ++i) ASSERT_EQ(ga[i].delta_angle_rad, gb[i].delta_angle_rad);
  const auto ta = a.truth(), tb = b.truth();
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t i = 0; i < ta.size(); ++i) {
    ASSERT_EQ(tb[i].markers.size(), kSubject);  // GROUND_TRUTH carries no scene markers
    ASSERT_EQ(ta[i].x_m, tb[i].x_m);
    ASSERT_EQ(ta[i].yaw_rad, tb[i].yaw_rad);
    for (size_t k = 0; k < kSubject; ++k) ASSERT_EQ(ta[i].markers[k].p_m, tb[i].markers[k].p_m);
  }
  const auto ma = a.mocap(), mb = b.mocap();
  ASSERT_EQ(ma.size(), mb.size());
  size_t scene_seen = 0;
  for (size_t i = 0; i < ma.size(); ++i) {
    ASSERT_EQ(ma[i].markers.size(), kSubject);
    ASSERT_EQ(mb[i].markers.size(), kSubject + with.scene.markers.size());
    ASSERT_EQ(ma[i].time_us, mb[i].time_us);
    for (size_t k = 0; k < kSubject; ++k) {
      const Marker &x = ma[i].markers[k], &y = mb[i].markers[k];
      ASSERT_EQ(x.label, y.label);
      ASSERT_EQ(x.id, y.id);
      ASSERT_EQ(x.visible, y.visible);
      if (x.visible) {
        ASSERT_EQ(x.p_m, y.p_m);
        ASSERT_EQ(x.residual_m, y.residual_m);
      }
    }
    for (size_t k = kSubject; k < mb[i].markers.size(); ++k) scene_seen += mb[i].markers[k].visible;
  }
  EXPECT_GT(scene_seen, 0u);
}

TEST(SimScene, RejectsAClashingOrRepeatedLabel) {
  ScenarioConfig c = namedScenario("straight_20m");
  c.scene.markers = {{"PELVIS", {3, 0, 0}}};
  EXPECT_THROW(Scenario(c, 1, 0), std::invalid_argument);
  c.scene.markers = {{"X", {3, 0, 0}}, {"X", {4, 0, 0}}};
  EXPECT_THROW(Scenario(c, 1, 0), std::invalid_argument);
}

TEST(Survey, ParsesWithHeaderBlanksAndComments) {
  const auto m = parseSurvey("label,x_m,y_m,z_m\n# a comment\n\nFID_01_A, 2.5, 0.6, 0.01\r\nP,-1e-3,2,3\n");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].label, "FID_01_A");
  EXPECT_DOUBLE_EQ(m[0].world_m.y(), 0.6);
  EXPECT_DOUBLE_EQ(m[1].world_m.x(), -1e-3);
  const auto back = parseSurvey(formatSurvey(m));  // 6 decimals: 1 um
  ASSERT_EQ(back.size(), 2u);
  EXPECT_NEAR((back[0].world_m - m[0].world_m).norm(), 0.0, 1e-6);
  EXPECT_TRUE(parseSurvey("").empty());
}

TEST(Survey, ErrorsNameTheLineAndWhatWasExpected) {
  EXPECT_NE(expectInvalid("A,1,2,3\nA,4,5,6\n").find("line 2: label 'A' listed twice"), std::string::npos);
  EXPECT_NE(expectInvalid("label,x,y,z\nA,1,2\n").find("line 2: expected label,x_m,y_m,z_m"), std::string::npos);
  EXPECT_NE(expectInvalid("A,1,2,3\n# c\nB,1,two,3\n").find("line 3:"), std::string::npos);
  EXPECT_NE(expectInvalid("A,1,2,3\nB,1,2,nan\n").find("three finite numbers"), std::string::npos);
  EXPECT_NE(expectInvalid("A,1,2,3\nB,1,2,3x\n").find("line 2"), std::string::npos);
  EXPECT_NE(expectInvalid("label,x,y,z\nlabel,x,y,z\n").find("line 2"), std::string::npos);  // one header only
  EXPECT_NE(expectInvalid(",1,2,3\n").find("line 1: empty label"), std::string::npos);
}

TEST(SceneConfig, MissingFilesNameTheKeyAndThePath) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "mocart_scene_cfg_test";
  std::filesystem::create_directories(dir);
  const auto errorOf = [&](const std::string& yaml) -> std::string {
    std::ofstream((dir / "session.yaml").string()) << yaml;
    try {
      loadSessionConfig((dir / "session.yaml").string());
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const std::string e1 = errorOf("sim:\n  scene:\n    markers_file: nowhere.csv\n");
  EXPECT_NE(e1.find("sim.scene.markers_file"), std::string::npos) << e1;
  EXPECT_NE(e1.find((dir / "nowhere.csv").string()), std::string::npos) << e1;  // relative to the session file
  const std::string e2 = errorOf("fiducials:\n  survey_file: none.csv\n");
  EXPECT_NE(e2.find("fiducials.survey_file"), std::string::npos) << e2;
  EXPECT_NE(e2.find((dir / "none.csv").string()), std::string::npos) << e2;
  std::ofstream((dir / "bad.csv").string()) << "A,1,2,3\nA,1,2,3\n";
  const std::string e3 = errorOf("fiducials:\n  survey_file: bad.csv\n");
  EXPECT_NE(e3.find("fiducials.survey_file"), std::string::npos) << e3;
  EXPECT_NE(e3.find("line 2"), std::string::npos) << e3;
  std::ofstream((dir / "ok.csv").string()) << "label,x_m,y_m,z_m\nS,2.5,0.6,0.01\n";
  std::ofstream((dir / "session.yaml").string()) << "sim:\n  scene:\n    markers_file: ok.csv\n    view_max_x_m: 4\n"
                                                    "fiducials:\n  survey_file: ok.csv\n";
  const SessionConfig c = loadSessionConfig((dir / "session.yaml").string());
  ASSERT_EQ(c.sim.scene.markers.size(), 1u);
  EXPECT_EQ(c.sim.scene.markers[0].label, "S");
  EXPECT_DOUBLE_EQ(c.sim.scene.view.max_x_m, 4.0);
  ASSERT_EQ(c.estimator.fiducials.markers.size(), 1u);
  // The scenario built from the session carries the scene.
  EXPECT_EQ(scenarioFor("straight_20m", c).scene.markers.size(), 1u);
  std::filesystem::remove_all(dir);
}

TEST(SceneLayout, LocationsEverySpacingAlongTheLoopNotCloseToTheFirstAgain) {
  const Path loop = Path::rectangle(36, 20, 1.0, true);  // 112 - 4 (2 - pi / 2) = 110.28 m
  SceneLayoutOptions o;
  o.spacing_m = 20.0;
  const SceneLayout l = layoutScene(loop, o);
  // 2.5, 22.5, ..., 102.5: the last is 110.28 - 102.5 + 2.5 = 10.28 m (>= 10 m, half the spacing) before 01.
  ASSERT_EQ(l.locations.size(), 6u);
  for (size_t i = 0; i < l.locations.size(); ++i) {
    EXPECT_EQ(l.locations[i].number, static_cast<int>(i) + 1);
    EXPECT_NEAR(l.locations[i].arc_m, 2.5 + 20.0 * static_cast<double>(i), 1e-9);
  }
  EXPECT_EQ(l.scene.size(), 4u * 6u);
  EXPECT_EQ(l.survey.size(), 3u * 6u);
  // With 25 m: 2.5, 27.5, 52.5, 77.5; 102.5 would be 10.28 m before 01 (< 12.5 m, half the spacing).
  o.spacing_m = 25.0;
  EXPECT_EQ(layoutScene(loop, o).locations.size(), 4u);
  // An open path: up to its end.
  o.spacing_m = 10.0;
  EXPECT_EQ(layoutScene(Path::straight(20), o).locations.size(), 2u);  // 2.5, 12.5
  o.spacing_m = 0.0;
  EXPECT_EQ(layoutScene(loop, o).locations.size(), 1u);
}

TEST(SceneLayout, ClusterGeometryAndLabels) {
  SceneLayoutOptions o;
  o.spacing_m = 0.0;
  o.survey_sd_m = 0.0;
  const SceneLayout l = layoutScene(Path::straight(20), o);
  ASSERT_EQ(l.scene.size(), 4u);
  std::map<std::string, Eigen::Vector3d> p;
  for (const auto& m : l.scene) p[m.label] = m.world_m;
  ASSERT_EQ(p.size(), 4u);
  const Eigen::Vector3d A = p.at("FID_01_A"), B = p.at("FID_01_B"), C = p.at("FID_01_C"), S = p.at("STILL_01");
  EXPECT_NEAR((A - Eigen::Vector3d(2.5, 0.6, 0.01)).norm(), 0.0, 1e-12);  // 0.6 m left of the path point at 2.5 m
  EXPECT_NEAR((B - A).norm(), 0.15, 1e-12);
  EXPECT_NEAR((C - A).norm(), 0.15, 1e-12);
  EXPECT_NEAR((B - A).dot(C - A), 0.0, 1e-12);  // a right triangle
  EXPECT_NEAR(C.y(), 0.75, 1e-12);              // C away from the path
  EXPECT_NEAR(S.y(), 0.85, 1e-12);              // STILL 0.25 m further from the path than A
  for (const auto& m : l.scene) EXPECT_DOUBLE_EQ(m.world_m.z(), 0.01);
  // Only the fiducials are surveyed; with no survey error exactly where they are.
  ASSERT_EQ(l.survey.size(), 3u);
  for (const auto& m : l.survey) {
    EXPECT_EQ(m.label.rfind("FID_01_", 0), 0u);
    EXPECT_EQ(m.world_m, p.at(m.label));
  }
  // The whole cluster is in the default view from the start pose: a still cart at the start sees it.
  const MocapView view;
  for (const auto& m : l.scene) EXPECT_TRUE(view.contains(worldToCart(0, 0, 0, m.world_m))) << m.label;
  EXPECT_EQ(fiducialLabel(12, 'B'), "FID_12_B");
  EXPECT_EQ(stillLabel(103), "STILL_103");
}

TEST(SceneLayout, SurveyErrorHasTheGivenSdAndAKnockedFiducialMovesOnlyTheTruth) {
  SceneLayoutOptions o;
  o.spacing_m = 0.5;
  o.survey_sd_m = 0.001;
  o.misplaced = {{"FID_03_A", {0.3, 0.0, 0.0}}};
  const SceneLayout l = layoutScene(Path::straight(500), o);
  ASSERT_EQ(l.locations.size(), 996u);  // 2.5, 3.0, ..., 500.0
  std::map<std::string, Eigen::Vector3d> truth;
  for (const auto& m : l.scene) truth[m.label] = m.world_m;
  std::vector<double> ex, ey;
  for (const auto& m : l.survey) {
    const Eigen::Vector3d e = m.world_m - truth.at(m.label);
    if (m.label == "FID_03_A") {
      EXPECT_NEAR(e.x(), -0.3, 0.005);  // the survey still says where it was
      continue;
    }
    EXPECT_EQ(e.z(), 0.0);  // horizontal only
    ex.push_back(e.x());
    ey.push_back(e.y());
  }
  // 2987 samples per axis: the s.d.'s standard error is 1.3 %.
  EXPECT_NEAR(sd(ex), 0.001, 0.0001);
  EXPECT_NEAR(sd(ey), 0.001, 0.0001);
  // Another seed, another survey; the same seed, the same.
  SceneLayoutOptions o2 = o;
  EXPECT_EQ(layoutScene(Path::straight(500), o2).survey[0].world_m, l.survey[0].world_m);
  o2.seed = 2;
  EXPECT_NE(layoutScene(Path::straight(500), o2).survey[0].world_m, l.survey[0].world_m);
  o2.misplaced = {{"STILL_01", {0.1, 0, 0}}};  // not a fiducial
  EXPECT_THROW(layoutScene(Path::straight(500), o2), std::invalid_argument);
  o2.misplaced.clear();
  o2.spacing_m = -1;
  EXPECT_THROW(layoutScene(Path::straight(500), o2), std::invalid_argument);
}
