// The simulation: paths, exact ground truth, determinism, and the error models' documented figures.
#include "mocart/core/geometry.hpp"
#include "mocart/core/metrics.hpp"
#include "mocart/core/sim/path.hpp"
#include "mocart/core/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace mocart;
using namespace mocart::sim;

TEST(Path, RectangleHasTheCorridorLengthAndCloses) {
  const Path p = Path::rectangle(36, 20, 1.0, true);
  // 2 (36 + 20) minus, at each of 4 corners, 2r for the cut legs plus the quarter arc pi r / 2.
  EXPECT_NEAR(p.length(), 112.0 - 4 * (2.0 - kPi / 2), 1e-9);
  EXPECT_TRUE(p.closed());
  const PathPoint end = p.at(p.length());
  EXPECT_NEAR(end.x_m, 0.0, 1e-9);
  EXPECT_NEAR(end.y_m, 0.0, 1e-9);
  EXPECT_NEAR(end.yaw_rad, -2 * kPi, 1e-9);  // clockwise: one full right turn
  EXPECT_NEAR(Path::rectangle(36, 20, 1.0, false).at(p.length()).yaw_rad, 2 * kPi, 1e-9);
  // The first corner of the clockwise loop is at x = 18 and turns toward -y.
  EXPECT_LT(p.at(18.0 + kPi / 2).y_m, -0.5);
}

TEST(Path, ContinuousAcrossSegments) {
  const Path p = Path::rectangle(36, 20, 1.0, false);
  for (double s = 0.01; s < p.length(); s += 0.5) {
    const PathPoint a = p.at(s), b = p.at(s + 0.01);
    EXPECT_NEAR(std::hypot(b.x_m - a.x_m, b.y_m - a.y_m), 0.01, 1e-6) << "at s = " << s;
  }
}

TEST(Scenario, SameSeedGivesIdenticalDataAndAnotherSeedDoesNot) {
  const ScenarioConfig c = namedScenario("straight_20m");
  Scenario a(c, 7, 0), b(c, 7, 0), d(c, 8, 0);
  const auto ea = a.encoders(), eb = b.encoders(), ed = d.encoders();
  ASSERT_EQ(ea.size(), eb.size());
  for (size_t i = 0; i < ea.size(); ++i) {
    ASSERT_EQ(ea[i].left_count, eb[i].left_count);
    ASSERT_EQ(ea[i].right_count, eb[i].right_count);
  }
  const auto ga = a.gyro(), gb = b.gyro(), gd = d.gyro();
  for (size_t i = 0; i < ga.size(); ++i) ASSERT_EQ(ga[i].delta_angle_rad, gb[i].delta_angle_rad);  // bit for bit
  const auto ma = a.mocap(), mb = b.mocap();
  for (size_t i = 0; i < ma.size(); ++i) {
    for (size_t k = 0; k < ma[i].markers.size(); ++k) {
      ASSERT_EQ(ma[i].markers[k].visible, mb[i].markers[k].visible);
      if (ma[i].markers[k].visible) {
        ASSERT_EQ(ma[i].markers[k].p_m, mb[i].markers[k].p_m);
      }
    }
  }
  bool differs = false;
  for (size_t i = 0; i < ga.size() && !differs; ++i) differs = ga[i].delta_angle_rad != gd[i].delta_angle_rad;
  EXPECT_TRUE(differs);
}

TEST(Scenario, StraightWalkTruthEndsAtTheLengthAfterStandstills) {
  Scenario s(namedScenario("straight_20m"), 1, 0);
  const auto t = s.truth();
  EXPECT_NEAR(t.back().distance_m, 20.0, 1e-6);
  EXPECT_NEAR(t.back().x_m, 20.0, 1e-6);
  EXPECT_EQ(t.back().speed_mps, 0.0);
  // Standing still for the first 5 s: the encoders do not move (the gyro bias can be estimated).
  const auto e = s.encoders();
  for (const auto& x : e) {
    if (x.time_us > 4900000) break;
    ASSERT_EQ(x.left_count, e.front().left_count);
    ASSERT_EQ(x.right_count, e.front().right_count);
  }
}

TEST(Scenario, ShuttleMovesBackward) {
  Scenario s(namedScenario("shuttle"), 1, 0);
  const auto t = s.truth();
  double min_v = 0;
  for (const auto& x : t) min_v = std::min(min_v, x.speed_mps);
  EXPECT_LT(min_v, -0.5);
  EXPECT_NEAR(t.back().distance_m, 5.0, 1e-6);
}

TEST(Scenario, StanceFootIsStillInTheWorldApartFromSlipAndVibration) {
  ScenarioConfig c = namedScenario("straight_20m");
  c.gait.slip_mean_m = 0.0;
  c.gait.slip_sd_m = 0.0;
  c.gait.strike_vibration_m = 0.0;
  Scenario s(c, 3, 0);
  const auto t = s.truth();
  // Over consecutive truth samples in single support on the left, the left heel does not move.
  int checked = 0;
  for (size_t i = 1; i < t.size(); ++i) {
    if (t[i].stance == 1 && t[i - 1].stance == 1) {
      ASSERT_NEAR((t[i].markers[0].p_m - t[i - 1].markers[0].p_m).norm(), 0.0, 1e-9) << "at " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(Scenario, MocapNoiseMatchesThePapersFigures) {
  ScenarioConfig c = namedScenario("straight_20m");
  c.mocap.marker_dropout_per_s = 0.0;
  c.mocap.foot_occlusion_per_s = 0.0;
  Scenario s(c, 11, 0);
  const auto m = s.mocap();
  const auto t = s.truth();
  ASSERT_EQ(m.size(), t.size());
  std::vector<double> still, moving;
  for (size_t i = 0; i < m.size(); ++i) {
    const Eigen::Vector3d truth_cart = worldToCart(t[i].x_m, t[i].y_m, t[i].yaw_rad, t[i].markers[6].p_m);
    const double ex = m[i].markers[6].p_m.x() - truth_cart.x();
    if (t[i].speed_mps == 0.0 && t[i].time_us < 4000000) still.push_back(ex);
    if (std::abs(t[i].speed_mps) >= 1.25) moving.push_back(ex);
  }
  ASSERT_GT(still.size(), 300u);
  ASSERT_GT(moving.size(), 300u);
  EXPECT_NEAR(stats(still).sd, 0.024e-3, 0.004e-3);  // 0.024 mm with the cart still
  EXPECT_NEAR(stats(moving).sd, 2.27e-3, 0.35e-3);   // ~2.27 mm of vibration while moving
}

TEST(Scenario, UnknownScenarioNameIsRejected) {
  EXPECT_THROW(namedScenario("rectangle"), std::invalid_argument);
  EXPECT_THROW(namedScenario("straight_xm"), std::invalid_argument);
  EXPECT_NEAR(namedScenario("straight_35.5m").straight_length_m, 35.5, 1e-12);
}
