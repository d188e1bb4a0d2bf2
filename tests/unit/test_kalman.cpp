// The foot-referenced Kalman filter: predict and update against hand-computed numbers.
#include "mocart/core/kalman.hpp"

#include <gtest/gtest.h>

using namespace mocart;

namespace {
constexpr int kS = SpeedKalman::kDistance;
constexpr int kV = SpeedKalman::kSpeed;
}  // namespace

TEST(SpeedKalman, PredictPropagatesCovarianceWithWhiteAcceleration) {
  SpeedKalmanConfig c;
  c.accel_noise_mps2 = 2.0;      // q = 4
  c.initial_speed_sd_mps = 0.5;  // P_vv = 0.25
  SpeedKalman kf(c);
  kf.predict(0.1);
  // P = F P F' + q [dt^3/3 dt^2/2; dt^2/2 dt], F = [1 dt; 0 1]
  // F P F' = [0.0025 0.025; 0.025 0.25]; qQ = [0.0013333 0.02; 0.02 0.4]
  EXPECT_NEAR(kf.covariance()(kS, kS), 0.0025 + 4 * 0.001 / 3, 1e-12);
  EXPECT_NEAR(kf.covariance()(kS, kV), 0.025 + 0.02, 1e-12);
  EXPECT_NEAR(kf.covariance()(kV, kV), 0.25 + 0.4, 1e-12);
}

TEST(SpeedKalman, UpdateUsesTheKalmanGain) {
  SpeedKalmanConfig c;
  c.initial_speed_sd_mps = 1.0;  // P_vv = 1
  c.speed_meas_noise_mps = 1.0;  // R = 1
  c.gate_sigma = 10;
  SpeedKalman kf(c);
  ASSERT_TRUE(kf.updateSpeed(2.0));
  // K_v = P_vv / (P_vv + R) = 0.5: v = 1.0, P_vv = 0.5; P_sv = 0 so the distance is untouched.
  EXPECT_NEAR(kf.speed(), 1.0, 1e-12);
  EXPECT_NEAR(kf.covariance()(kV, kV), 0.5, 1e-12);
  EXPECT_NEAR(kf.distance(), 0.0, 1e-12);
}

TEST(SpeedKalman, GateRejectsOutliers) {
  SpeedKalmanConfig c;
  c.initial_speed_sd_mps = 0.1;
  c.speed_meas_noise_mps = 0.1;
  c.gate_sigma = 3.0;
  SpeedKalman kf(c);
  // S = 0.01 + 0.01 = 0.02, sqrt = 0.1414; 1 m/s is 7.07 sigma away.
  EXPECT_FALSE(kf.updateSpeed(1.0));
  EXPECT_NEAR(kf.lastInnovationSigma(), 7.0711, 1e-3);
  EXPECT_NEAR(kf.speed(), 0.0, 1e-12);
}

TEST(SpeedKalman, TracksConstantSpeedAndIntegratesDistance) {
  SpeedKalmanConfig c;
  SpeedKalman kf(c);
  for (int i = 0; i < 1000; ++i) {
    kf.predict(0.01);
    // Ramp in within the gate, then hold 1.2 m/s.
    kf.updateSpeed(std::min(1.2, 0.012 * i));
  }
  EXPECT_NEAR(kf.speed(), 1.2, 1e-3);
  // True distance: ramp 0..1.2 over 1 s (0.6 m) then 9 s at 1.2 (10.8 m) = 11.4 m; the filter lags slightly.
  EXPECT_NEAR(kf.distance(), 11.4, 0.05);
}

TEST(SpeedKalman, ResetSpeedKeepsTheDistanceAndForgetsTheCorrelation) {
  SpeedKalmanConfig c;
  c.accel_noise_mps2 = 2.0;      // q = 4
  c.initial_speed_sd_mps = 0.5;  // P_vv = 0.25
  SpeedKalman kf(c);
  kf.predict(0.1);  // P as in PredictPropagatesCovarianceWithWhiteAcceleration: P_ss = 0.0038333, P_sv = 0.045
  ASSERT_TRUE(kf.updateSpeed(0.2, 1.0));
  const double distance_m = kf.distance();
  ASSERT_NE(distance_m, 0.0);  // the update moved the distance through P_sv
  kf.resetSpeed(1.3, 0.12);
  EXPECT_EQ(kf.distance(), distance_m);
  EXPECT_EQ(kf.speed(), 1.3);
  EXPECT_NEAR(kf.covariance()(kV, kV), 0.12 * 0.12, 1e-15);
  EXPECT_EQ(kf.covariance()(kS, kV), 0.0);
  EXPECT_EQ(kf.covariance()(kV, kS), 0.0);
}
