// Eq. 3-5 with hand-computed values.
#include "mocart/core/geometry.hpp"
#include "mocart/core/odometry.hpp"

#include <gtest/gtest.h>

using namespace mocart;

namespace {
WheelGeometry geom() {
  WheelGeometry g;
  g.left_diameter_m = 0.2;
  g.right_diameter_m = 0.2;
  g.counts_per_rev = 1000;
  g.separation_m = 0.5;
  return g;
}
EncoderSample enc(int64_t t_us, int64_t l, int64_t r, int64_t seq = 0) {
  EncoderSample s;
  s.time_us = t_us;
  s.left_count = l;
  s.right_count = r;
  s.seq = seq;
  return s;
}
}  // namespace

TEST(Eq3, WheelTravelIsPiDiameterTimesRevolutions) {
  // 500 counts of 1000 per revolution on a 0.2 m wheel: 0.5 * pi * 0.2 = 0.314159265 m.
  const WheelTravel w = wheelTravel(500, -250, geom());
  EXPECT_NEAR(w.left_m, 0.3141592654, 1e-9);
  EXPECT_NEAR(w.right_m, -0.1570796327, 1e-9);
}

TEST(Eq3, UnequalDiametersScaleEachWheel) {
  WheelGeometry g = geom();
  g.right_diameter_m = 0.202;
  const WheelTravel w = wheelTravel(1000, 1000, g);
  EXPECT_NEAR(w.left_m, kPi * 0.2, 1e-12);
  EXPECT_NEAR(w.right_m, kPi * 0.202, 1e-12);
}

TEST(Eq3, BodyIncrementIsMeanAndDifferenceOverSeparation) {
  const BodyIncrement b = bodyIncrement({0.30, 0.40}, 0.5);
  EXPECT_NEAR(b.ds_m, 0.35, 1e-12);
  EXPECT_NEAR(b.dyaw_rad, 0.2, 1e-12);  // (0.40 - 0.30) / 0.5
}

TEST(Eq4, StraightStepAlongHeading) {
  const Planar p = deadReckonStep({1.0, 2.0, kPi / 2}, 0.5, 0.0);
  EXPECT_NEAR(p.x_m, 1.0, 1e-12);
  EXPECT_NEAR(p.y_m, 2.5, 1e-12);
  EXPECT_NEAR(p.yaw_rad, kPi / 2, 1e-12);
}

TEST(Eq4, MidpointHeadingOnATurn) {
  // ds = 1, dyaw = 0.2 from heading 0: x = cos(0.1), y = sin(0.1).
  const Planar p = deadReckonStep({0, 0, 0}, 1.0, 0.2);
  EXPECT_NEAR(p.x_m, 0.9950041653, 1e-9);
  EXPECT_NEAR(p.y_m, 0.0998334166, 1e-9);
  EXPECT_NEAR(p.yaw_rad, 0.2, 1e-12);
}

TEST(WheelOdometry, FirstSampleSetsOriginAndPureRotationStaysInPlace) {
  WheelOdometry o(geom());
  EXPECT_TRUE(o.update(enc(0, 100, 100)).valid);
  // Wheels in opposite directions by a quarter turn of the cart: each wheel travels b/2 * pi/2.
  const double arc = 0.25 * kPi / 2.0;
  const int64_t counts = static_cast<int64_t>(std::llround(arc / (kPi * 0.2) * 1000.0));  // 625 counts
  EXPECT_EQ(counts, 625);
  const CartPose p = o.update(enc(1000000, 100 - counts, 100 + counts));
  EXPECT_NEAR(p.x_m, 0.0, 1e-12);
  EXPECT_NEAR(p.y_m, 0.0, 1e-12);
  EXPECT_NEAR(p.yaw_rad, kPi / 2, 1e-3);  // 625 counts = 0.39270 m of 0.392699 m
  EXPECT_NEAR(p.yaw_rate_radps, kPi / 2, 1e-3);
}

// The headers' promise: update() always returns a pose, the first one at the origin (odometry valid, gyro not yet).
TEST(Odometry, TheFirstSampleGivesAPoseAtTheOrigin) {
  WheelOdometry o(geom());
  const CartPose w = o.update(enc(5000, 123, -45));
  EXPECT_EQ(w.time_us, 5000);
  EXPECT_TRUE(w.valid);
  EXPECT_EQ(w.x_m, 0.0);
  EXPECT_EQ(w.y_m, 0.0);
  EXPECT_EQ(w.yaw_rad, 0.0);
  EXPECT_EQ(w.forward_speed_mps, 0.0);
  GyroOdometry g(geom(), GyroBiasConfig{1.0});
  const CartPose h = g.update(enc(5000, 123, -45));
  EXPECT_EQ(h.time_us, 5000);
  EXPECT_FALSE(h.valid);  // no heading yet: no gyro data, no bias estimate
  EXPECT_EQ(h.x_m, 0.0);
  EXPECT_EQ(h.yaw_rad, 0.0);
}

TEST(GyroOdometry, BiasFromInitialStandstillIsRemoved) {
  GyroOdometry g(geom(), GyroBiasConfig{1.0});
  const double bias = 0.01;  // rad/s
  int64_t t = 0;
  g.update(enc(t, 0, 0));
  // 2 s still at 100 Hz: the gyro reads only its bias.
  for (int i = 0; i < 200; ++i) {
    t += 10000;
    GyroSample s;
    s.time_us = t;
    s.yaw_rate_radps = bias;
    s.dt_s = 0.01;
    ASSERT_TRUE(g.addGyro(s));
    g.update(enc(t, 0, 0));
  }
  EXPECT_NEAR(g.stillTime(), 2.0, 1e-9);
  // Then 1 s straight at 1 m/s (1000/(pi*0.2) = 1591.55 counts per metre) with a true rate of 0.
  CartPose p;
  for (int i = 1; i <= 100; ++i) {
    t += 10000;
    GyroSample s;
    s.time_us = t;
    s.yaw_rate_radps = bias;
    s.dt_s = 0.01;
    g.addGyro(s);
    const auto c = static_cast<int64_t>(std::llround(i * 0.01 * 1000.0 / (kPi * 0.2)));
    p = g.update(enc(t, c, c));
  }
  EXPECT_TRUE(g.biasReady());
  EXPECT_NEAR(g.bias(), bias, 1e-12);
  EXPECT_NEAR(p.yaw_rad, 0.0, 1e-9);  // Eq. 5 with the bias removed
  EXPECT_NEAR(p.x_m, 1.0, 1e-3);
  EXPECT_TRUE(p.valid);
}

TEST(GyroOdometry, ASessionThatStartsMovingNeverHasAValidGyroPose) {
  // No initial standstill: the bias is never estimated, so the heading cannot be trusted (lcmtypes/README.md),
  // though gyro data arrives; the pose itself is still computed (with a zero bias).
  GyroOdometry g(geom(), GyroBiasConfig{1.0});
  constexpr double kBiasRadps = 0.01;
  constexpr int kSteps = 300;  // 3 s at 100 Hz, moving throughout
  int64_t t = 0;
  EXPECT_FALSE(g.update(enc(t, 0, 0)).valid);
  CartPose p;
  for (int i = 1; i <= kSteps; ++i) {
    t += 10000;
    GyroSample s;
    s.time_us = t;
    s.yaw_rate_radps = kBiasRadps;
    s.dt_s = 0.01;
    ASSERT_TRUE(g.addGyro(s));
    p = g.update(enc(t, 16 * i, 16 * i));
    ASSERT_FALSE(p.valid) << i;
  }
  EXPECT_FALSE(g.biasReady());
  EXPECT_NEAR(p.yaw_rad, kBiasRadps * (kSteps - 1) * 0.01, 1e-9);  // the uncorrected bias, integrated
}

TEST(GyroOdometry, AfterARestoreTheBiasIsReestimatedAtTheNextStandstill) {
  constexpr double kBias0 = 0.01, kBias1 = 0.012;  // rad/s: the bias drifted while the estimator was down
  constexpr double kCountsPerM = 1000.0 / (kPi * 0.2);
  GyroOdometry g(geom(), GyroBiasConfig{1.0});
  int64_t t = 0, lc = 0, rc = 0;
  auto step = [&](GyroOdometry& o, double rate, int64_t dl, int64_t dr) {
    t += 10000;
    GyroSample s;
    s.time_us = t;
    s.yaw_rate_radps = rate;
    s.dt_s = 0.01;
    o.addGyro(s);
    lc += dl, rc += dr;
    return o.update(enc(t, lc, rc));
  };
  g.update(enc(t, 0, 0));
  for (int i = 0; i < 150; ++i) step(g, kBias0, 0, 0);
  CartPose before;
  for (int i = 0; i < 50; ++i) before = step(g, kBias0, 16, 16);
  ASSERT_TRUE(before.valid);
  StateWriter w;
  g.save(w);
  GyroOdometry r(geom(), GyroBiasConfig{1.0});
  StateReader rd(w.data());
  ASSERT_TRUE(r.restore(rd));
  // Across a 1 s gap the encoders turned 0.1 rad to the left; the gyro saw none of it.
  t += 1000000 - 10000;
  const int64_t dl = 1000, dr = dl + static_cast<int64_t>(std::llround(0.1 * 0.5 * kCountsPerM));
  const CartPose gap = step(r, kBias1, dl, dr);
  EXPECT_NEAR(gap.yaw_rad - before.yaw_rad, static_cast<double>(dr - dl) / kCountsPerM / 0.5, 1e-12);
  EXPECT_NEAR(gap.distance_m - before.distance_m, 0.5 * static_cast<double>(dl + dr) / kCountsPerM, 1e-12);
  EXPECT_FALSE(gap.valid);
  EXPECT_FALSE(r.biasReady());
  for (int i = 0; i < 100; ++i) ASSERT_FALSE(step(r, kBias1, 16, 16).valid) << "moving, " << i;
  for (int i = 0; i < 99; ++i) ASSERT_FALSE(step(r, kBias1, 0, 0).valid) << "still for less than 1 s, " << i;
  EXPECT_TRUE(step(r, kBias1, 0, 0).valid);  // 1 s still: re-estimated
  EXPECT_TRUE(r.biasReady());
  EXPECT_NEAR(r.bias(), kBias1, 1e-12);
}

TEST(GyroOdometry, InvalidAndNonFiniteSamplesAreRejected) {
  GyroOdometry g(geom(), GyroBiasConfig{});
  GyroSample s;
  s.dt_s = 0.01;
  s.valid = false;
  EXPECT_FALSE(g.addGyro(s));
  s.valid = true;
  s.yaw_rate_radps = std::nan("");
  EXPECT_FALSE(g.addGyro(s));
  s.yaw_rate_radps = 0.1;
  s.dt_s = 0.0;
  EXPECT_FALSE(g.addGyro(s));
}
