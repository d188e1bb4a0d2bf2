// Eq. 1-2 on synthetic frames: a stance foot still in the world, a cart moving under it.
#include "mocart/core/foot_reference.hpp"

#include <gtest/gtest.h>

using namespace mocart;

namespace {
// A frame at time t (s) with the cart at world x = cart_x: the left foot stands at world x = 2.0 (on the floor),
// the right foot is lifted (swing) at world x = 1.0 + 3 * t.
MocapFrame frame(double t, double cart_x, bool left_visible = true, bool right_visible = true) {
  MocapFrame f;
  f.time_us = static_cast<int64_t>(t * 1e6);
  const char* lnames[] = {"L_HEEL", "L_INSTEP", "L_TOE"};
  const char* rnames[] = {"R_HEEL", "R_INSTEP", "R_TOE"};
  const double offs[] = {-0.06, 0.06, 0.16}, zs[] = {0.035, 0.07, 0.025};
  for (int i = 0; i < 3; ++i) {
    Marker m;
    m.label = lnames[i];
    m.visible = left_visible;
    m.p_m = {2.0 + offs[i] - cart_x, 0.1, zs[i]};
    f.markers.push_back(m);
    Marker r;
    r.label = rnames[i];
    r.visible = right_visible;
    r.p_m = {1.0 + 3 * t + offs[i] - cart_x, -0.1, zs[i] + 0.08};
    f.markers.push_back(r);
  }
  return f;
}
}  // namespace

TEST(FootReferenced, RawDistanceIsMinusTheStanceFootDisplacement) {
  FootReferenced fr(FootConfig{});
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.01 * k;
    const auto step = fr.update(frame(t, 1.0 * t));  // cart at 1 m/s
    if (k > 0) {
      EXPECT_EQ(step.stance, Foot::kLeft);
    }
  }
  // Eq. 2: sum of stance displacements = 1.0 m exactly.
  EXPECT_NEAR(fr.rawPose().distance_m, 1.0, 1e-9);
  EXPECT_NEAR(fr.rawPose().forward_speed_mps, 1.0, 1e-9);
  EXPECT_EQ(fr.counters().frames_without_stance, 0);
}

TEST(FootReferenced, BackwardCartMotionGivesNegativeDistance) {
  FootReferenced fr(FootConfig{});
  for (int k = 0; k <= 50; ++k) fr.update(frame(0.01 * k, -0.8 * 0.01 * k));
  EXPECT_NEAR(fr.rawPose().distance_m, -0.4, 1e-9);
  EXPECT_LT(fr.filteredPose().forward_speed_mps, -0.5);
}

TEST(FootReferenced, KalmanBridgesAnOccludedStanceFootWhereRawLosesDistance) {
  FootConfig c;
  FootReferenced fr(c);
  for (int k = 0; k <= 300; ++k) {
    const double t = 0.01 * k;
    const bool hidden = k > 200 && k <= 220;  // 0.2 s occlusion of the stance foot at constant 1 m/s
    fr.update(frame(t, 1.0 * t, !hidden, true));
  }
  // Raw misses the 21 frame intervals without a visible pair (0.21 m); the filter predicts through them.
  EXPECT_NEAR(fr.rawPose().distance_m, 3.0 - 0.21, 1e-9);
  EXPECT_EQ(fr.counters().frames_without_stance, 21);
  EXPECT_NEAR(fr.filteredPose().distance_m, 3.0, 0.03);
}

TEST(FootReferenced, AStanceFootSeenAboveTheFloorGivesNoMeasurement) {
  FootConfig c;
  c.stance_max_height_m = 0.02;  // every marker here is above 2 cm: no foot is grounded
  FootReferenced fr(c);
  for (int k = 0; k <= 10; ++k) fr.update(frame(0.01 * k, 0.01 * k));
  EXPECT_NEAR(fr.rawPose().distance_m, 0.0, 1e-12);
}
