// The fixed-interval RTS smoother (core/rts.hpp) over a constant-velocity filter: the filter lags a speed ramp, the
// smoother does not, and the smoother is never less certain than the filter.
#include "mocart/core/rts.hpp"
#include "mocart/sim/rng.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace mocart {
namespace {

using Smoother = RtsSmoother<2>;

struct RampRun {
  std::vector<double> t_s, v_true, v_filt;
  std::vector<Smoother::Smoothed> smoothed;
  std::vector<Eigen::Matrix2d> P_filt;
};

/// Speed ramps from 0 at 0.5 m/s^2 for 4 s, measured at 100 Hz (with noise of s.d. noise_mps); the filter assumes
/// 0.1 m/s measurement noise and white acceleration noise of 0.1 m/s^2, so it lags the ramp.
RampRun rampRun(double noise_mps = 0.0, uint64_t seed = 7) {
  const double dt = 0.01, accel = 0.5, q = 0.1 * 0.1, r = 0.1 * 0.1;
  sim::Rng rng(seed, 1);
  RampRun run;
  Smoother smoother;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  Eigen::Matrix2d P = Eigen::Matrix2d::Identity() * 1e-4;
  Eigen::Matrix2d F;
  F << 1, dt, 0, 1;
  Eigen::Matrix2d Q;
  Q << dt * dt * dt / 3, dt * dt / 2, dt * dt / 2, dt;
  Q *= q;
  for (int k = 0; k <= 400; ++k) {
    const double t = k * dt;
    if (k > 0) {
      x = F * x;
      P = F * P * F.transpose() + Q;
    }
    const Eigen::Vector2d x_prior = x;
    const Eigen::Matrix2d P_prior = P;
    const double z = accel * t + noise_mps * rng.normal();
    const double S = P(1, 1) + r;
    const Eigen::Vector2d K = P.col(1) / S;
    x += K * (z - x(1));
    Eigen::Matrix2d IKH = Eigen::Matrix2d::Identity();
    IKH.col(1) -= K;
    P = IKH * P;
    smoother.push(static_cast<int64_t>(std::llround(t * 1e6)), F, x_prior, P_prior, x, P);
    run.t_s.push_back(t);
    run.v_true.push_back(accel * t);
    run.v_filt.push_back(x(1));
    run.P_filt.push_back(P);
  }
  run.smoothed = smoother.smooth();
  return run;
}

/// Mean of truth minus estimate over the middle of the ramp (away from both ends), m/s.
double meanLag(const RampRun& run, const std::vector<double>& v) {
  double sum = 0;
  int n = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    if (run.t_s[i] < 1.0 || run.t_s[i] > 3.0) continue;
    sum += run.v_true[i] - v[i];
    ++n;
  }
  return sum / n;
}

TEST(RtsSmoother, HasNoLagOnASpeedRampWhereTheFilterLags) {
  const RampRun run = rampRun();
  std::vector<double> v_smooth;
  for (const auto& s : run.smoothed) v_smooth.push_back(s.x(1));
  const double filt_lag = meanLag(run, run.v_filt), smooth_lag = meanLag(run, v_smooth);
  // Exact measurements: the filter trails the 0.5 m/s^2 ramp by its time constant (measured: 0.048 m/s, about
  // 0.1 s); the smoother, which sees the ramp go on after each instant, has none (measured: 1e-7 m/s).
  EXPECT_GT(filt_lag, 0.03);
  EXPECT_LT(std::abs(smooth_lag), 1e-4);
  // With 0.1 m/s noise, over 20 seeds: the smoothed mean error stays near zero, the filter's lag does not.
  double filt_sum = 0, smooth_sum = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    const RampRun noisy = rampRun(0.1, seed);
    std::vector<double> v;
    for (const auto& s : noisy.smoothed) v.push_back(s.x(1));
    filt_sum += meanLag(noisy, noisy.v_filt);
    smooth_sum += meanLag(noisy, v);
  }
  EXPECT_GT(filt_sum / 20, 0.03);
  EXPECT_LT(std::abs(smooth_sum / 20), 0.003);
  EXPECT_EQ(run.smoothed.front().time_us, 0);
  EXPECT_EQ(run.smoothed.back().time_us, 4000000);
}

TEST(RtsSmoother, LastStepIsTheFilteredEstimateAndNoStepIsLessCertain) {
  const RampRun run = rampRun();
  ASSERT_EQ(run.smoothed.size(), run.v_filt.size());
  EXPECT_DOUBLE_EQ(run.smoothed.back().x(1), run.v_filt.back());
  for (size_t i = 0; i < run.smoothed.size(); ++i) {
    EXPECT_LE(run.smoothed[i].P(1, 1), run.P_filt[i](1, 1) + 1e-15) << "step " << i;
    EXPECT_DOUBLE_EQ(run.smoothed[i].P(0, 1), run.smoothed[i].P(1, 0));
  }
}

TEST(RtsSmoother, EmptyHistorySmoothsToNothing) {
  Smoother s;
  EXPECT_TRUE(s.smooth().empty());
  s.pushPredicted(5, Eigen::Matrix2d::Identity(), Eigen::Vector2d(1, 2), Eigen::Matrix2d::Identity());
  const auto out = s.smooth();
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].x, Eigen::Vector2d(1, 2));
}

}  // namespace
}  // namespace mocart
