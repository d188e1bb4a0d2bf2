// The fused method (core/fused.hpp): zero-velocity updates hold the cart still and re-estimate the gyro bias at every
// stop, the covariance grows with distance and turning as Kelly's laws say, the end error of simulated rectangles is
// inside the pose's own 2-sigma ellipse, and the smoother is lag-free and at least as accurate as the filter.
#include "mocart/core/estimator.hpp"
#include "mocart/core/fused.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <tuple>
#include <vector>

using namespace mocart;

namespace {

constexpr double kDt = 0.01;  // 100 Hz encoders and gyro

/// A synthetic cart: drives (speed, yaw rate) segments, produces encoder counts and gyro samples of a gyro whose bias
/// is whatever bias_at(t) says, with the data sheet's angle random walk.
struct Synthetic {
  WheelGeometry g;
  GyroCalibration cal;
  OdometryUncertainty u;
  FusedConfig fc;
  double arw = 2.0e-4;
  std::mt19937_64 rng{7};
  double t = 0.0, left_m = 0.0, right_m = 0.0;
  int64_t seq = 0;
  FusedFilter filter{g, cal, u, fc, FootConfig{}, true};
  std::vector<CartPose> poses;
  double true_yaw = 0.0, true_x = 0.0, true_y = 0.0;

  void step(double v, double w, double bias) {
    std::normal_distribution<double> n(0.0, 1.0);
    t += kDt;
    const double ds = v * kDt, dyaw = w * kDt;
    const double mid = true_yaw + 0.5 * dyaw;
    true_x += ds * std::cos(mid);
    true_y += ds * std::sin(mid);
    true_yaw += dyaw;
    left_m += ds - 0.5 * g.separation_m * dyaw;
    right_m += ds + 0.5 * g.separation_m * dyaw;
    GyroSample gs;
    gs.time_us = static_cast<int64_t>(std::llround(t * 1e6));
    gs.seq = seq;
    gs.dt_s = kDt;
    gs.delta_angle_rad = dyaw + bias * kDt + arw * std::sqrt(kDt) * n(rng);
    gs.yaw_rate_radps = gs.delta_angle_rad / kDt;
    filter.addGyro(gs);
    EncoderSample e;
    e.time_us = gs.time_us;
    e.seq = seq++;
    const double per_count = kPi * g.left_diameter_m / g.counts_per_rev;
    e.left_count = static_cast<int64_t>(std::floor(left_m / per_count));
    e.right_count = static_cast<int64_t>(std::floor(right_m / per_count));
    poses.push_back(filter.update(e, false));
  }
  void run(double seconds, double v, double w, double bias) {
    const int n = static_cast<int>(std::llround(seconds / kDt));
    for (int i = 0; i < n; ++i) step(v, w, bias);
  }
  double biasSd() const { return std::sqrt(filter.covariance()(kFbias, kFbias)); }
};

double cov(const CartPose& p, int r, int c) { return p.covariance[static_cast<size_t>(3 * r + c)]; }

}  // namespace

TEST(Fused, NotValidUntilTheFirstBiasEstimateThenZuptHoldsThePositionStill) {
  Synthetic s;
  s.run(0.3, 0.0, 0.0, 5e-4);  // shorter than zupt_still_s: no bias estimate yet
  EXPECT_FALSE(s.poses.back().valid);
  EXPECT_FALSE(s.filter.biasKnown());
  s.run(20.0, 0.0, 0.0, 5e-4);
  EXPECT_TRUE(s.poses.back().valid);
  EXPECT_GT(s.filter.counters().zupt_updates, 0);
  EXPECT_EQ(s.filter.counters().stops, 1);
  for (const CartPose& p : s.poses) {
    EXPECT_EQ(p.x_m, 0.0);
    EXPECT_EQ(p.y_m, 0.0);
  }
  // The heading integrates only the first zupt_still_s of bias, and the bias update takes most of that back.
  const double undetected_drift = 5e-4 * s.fc.zupt_still_s;
  EXPECT_LT(std::abs(s.poses.back().yaw_rad), undetected_drift);
  // 19.5 s of zero-velocity updates: the bias to within 3 s.d. of the ARW over that time.
  const double zupt_sd = s.arw / std::sqrt(19.5);
  EXPECT_NEAR(s.filter.state()(kFbias), 5e-4, 3 * zupt_sd);
  EXPECT_LT(s.biasSd(), 1.5 * zupt_sd + s.cal.rate_random_walk_radps_per_sqrt_s * std::sqrt(19.5));
}

TEST(Fused, ReEstimatesTheBiasAtEveryStop) {
  // Still 10 s with bias b1, drive 20 s, the bias steps to b2 (a warm-up), stop 20 s, drive again.
  constexpr double b1 = 5e-4, b2 = 8e-4;
  Synthetic s;
  s.run(10.0, 0.0, 0.0, b1);
  const double after_first = s.filter.state()(kFbias);
  EXPECT_NEAR(after_first, b1, 3 * s.arw / std::sqrt(9.5));
  s.run(20.0, 1.2, 0.0, b2);
  s.run(20.0, 0.0, 0.0, b2);
  s.run(2.0, 1.2, 0.0, b2);
  EXPECT_EQ(s.filter.counters().stops, 2);
  const double after_second = s.filter.state()(kFbias);
  // The estimate follows the step: most of the way to b2 (the random-walk prior weighs the first stop a little).
  EXPECT_LT(std::abs(after_second - b2), 0.25 * (b2 - b1));
  EXPECT_GT(after_second, after_first + 0.5 * (b2 - b1));
}

TEST(Fused, CovarianceGrowsWithDistanceAsKellysLawsSay) {
  // Straight at 1.25 m/s after a 5 s standstill: cross-track from the residual bias (~ s^2) and the angle random walk
  // (~ s^1.5); along-track from the rolling noise (~ s^0.5) and the wheel scale (~ s).
  Synthetic s;
  s.run(5.0, 0.0, 0.0, 5e-4);
  const size_t start = s.poses.size();
  s.run(40.0 / 1.25, 1.25, 0.0, 5e-4);
  auto at = [&](double metres) { return s.poses[start + static_cast<size_t>(std::llround(metres / 1.25 / kDt)) - 1]; };
  double prev_cross = 0.0, prev_along = 0.0;
  for (size_t i = start; i < s.poses.size(); i += 50) {
    const double cross = cov(s.poses[i], 1, 1), along = cov(s.poses[i], 0, 0);
    EXPECT_GE(cross, prev_cross);
    EXPECT_GE(along, prev_along);
    prev_cross = cross;
    prev_along = along;
  }
  const double cross_slope = std::log(std::sqrt(cov(at(40), 1, 1) / cov(at(10), 1, 1))) / std::log(4.0);
  EXPECT_GE(cross_slope, 1.4);  // between the ARW's s^1.5 and the bias's s^2
  EXPECT_LE(cross_slope, 2.1);
  const double along_slope = std::log(std::sqrt(cov(at(40), 0, 0) / cov(at(10), 0, 0))) / std::log(4.0);
  EXPECT_GE(along_slope, 0.5);  // between the rolling noise's s^0.5 and the scale's s^1
  EXPECT_LE(along_slope, 1.05);
}

TEST(Fused, HeadingVarianceGrowsWithTheAngleTurned) {
  // The same time and distance, straight or around a 2 m circle: the circle adds the gyro scale's (angle x s.d.)^2.
  constexpr double v = 1.0, seconds = 4 * kPi * 2.0 / v;  // two full turns on the circle
  Synthetic straight, circle;
  straight.run(5.0, 0.0, 0.0, 5e-4);
  circle.run(5.0, 0.0, 0.0, 5e-4);
  straight.run(seconds, v, 0.0, 5e-4);
  // Monotone at every quarter turn (a heading update may take a little back in between).
  double prev = 0.0;
  const int n = static_cast<int>(std::llround(seconds / kDt));
  for (int i = 0; i < n; ++i) {
    circle.step(v, v / 2.0, 5e-4);
    if ((i + 1) % (n / 8) != 0) continue;
    const double yaw_var = cov(circle.poses.back(), 2, 2);
    EXPECT_GT(yaw_var, prev);
    prev = yaw_var;
  }
  const double turned = 4 * kPi;
  const double predicted = std::pow(turned * circle.u.gyro_scale_sd, 2);
  const double added = cov(circle.poses.back(), 2, 2) - cov(straight.poses.back(), 2, 2);
  EXPECT_GT(added, 0.7 * predicted);  // the encoder heading learns a little about the scale: a bit less
  EXPECT_LT(added, 1.1 * predicted);
}

namespace {

/// A simulated session's inputs in the estimator's processing order (time, then gyro < encoders < mocap).
struct SimRun {
  std::vector<CartPose> filtered, smoothed;
  std::vector<sim::TruthSample> truth;
};

SimRun runScenario(const std::string& name, uint64_t seed, const EstimatorConfig& cfg) {
  const sim::Scenario sc(sim::namedScenario(name), seed, 1'000'000'000'000);
  const auto enc = sc.encoders();
  const auto gyr = sc.gyro();
  const auto moc = sc.mocap();
  std::vector<std::tuple<int64_t, int, size_t>> order;
  for (size_t i = 0; i < gyr.size(); ++i) order.emplace_back(gyr[i].time_us, 0, i);
  for (size_t i = 0; i < enc.size(); ++i) order.emplace_back(enc[i].time_us, 1, i);
  for (size_t i = 0; i < moc.size(); ++i) order.emplace_back(moc[i].time_us, 2, i);
  std::sort(order.begin(), order.end());
  FusedFilter f(cfg.wheels, cfg.gyro, cfg.uncertainty, cfg.fused, cfg.foot);
  SimRun r;
  for (const auto& [t, s, i] : order) {
    if (s == 0) f.addGyro(gyr[i]);
    if (s == 1) r.filtered.push_back(f.update(enc[i], false));
    if (s == 2) f.addMocap(moc[i]);
  }
  r.smoothed = f.smoothed();
  r.truth = sc.truth();
  return r;
}

/// The simulated gyro's scale error removed, as a calibration from other sessions would (docs/fused.md).
EstimatorConfig calibrated() {
  EstimatorConfig c;
  c.gyro.scale_factor = 1.0 / (1.0 + sim::GyroModel{}.scale_error);
  return c;
}

/// The truth at t (the truth stream is at the encoder rate, on the same instants).
const sim::TruthSample& truthAt(const std::vector<sim::TruthSample>& truth, int64_t t) {
  auto it = std::lower_bound(truth.begin(), truth.end(), t,
                             [](const sim::TruthSample& s, int64_t x) { return s.time_us < x; });
  return it == truth.end() ? truth.back() : *it;
}

}  // namespace

TEST(Fused, EndErrorOfSimulatedRectanglesIsInsideItsTwoSigmaEllipse) {
  // Seeds outside the main job's protocol. The 2-sigma ellipse holds 86 % of a Gaussian's mass: most runs inside.
  const EstimatorConfig cfg = calibrated();
  int inside = 0, runs = 0;
  for (const auto& [name, seed] : std::vector<std::pair<std::string, uint64_t>>{{"rectangle_cw", 7001},
                                                                                {"rectangle_cw", 7002},
                                                                                {"rectangle_cw", 7003},
                                                                                {"rectangle_ccw", 7004},
                                                                                {"rectangle_ccw", 7005},
                                                                                {"rectangle_ccw", 7006}}) {
    const SimRun r = runScenario(name, seed, cfg);
    const CartPose& end = r.filtered.back();
    ASSERT_TRUE(end.valid);
    const sim::TruthSample& t = truthAt(r.truth, end.time_us);
    const Eigen::Vector2d e(end.x_m - t.x_m, end.y_m - t.y_m);
    Eigen::Matrix2d P;
    P << cov(end, 0, 0), cov(end, 0, 1), cov(end, 1, 0), cov(end, 1, 1);
    const double m2 = e.dot(P.inverse() * e);  // squared Mahalanobis distance; 2-sigma ellipse: m2 <= 4
    inside += m2 <= 4.0 ? 1 : 0;
    ++runs;
    // The heading's own 2-sigma as well, and a covariance that is not absurdly large: end error s.d. under 1 %.
    EXPECT_LT(std::abs(std::remainder(end.yaw_rad - t.yaw_rad, 2 * kPi)), 3 * std::sqrt(cov(end, 2, 2)))
        << name << " " << seed;
    EXPECT_LT(std::sqrt(P.trace()), 0.01 * t.distance_m) << name << " " << seed;
  }
  EXPECT_GE(inside, runs - 1) << inside << " of " << runs << " inside the 2-sigma ellipse";
}

TEST(Fused, SmootherCarriesALaterStopsBiasBackWithoutLag) {
  // Still 10 s (bias b1), drive 30 s straight while the bias is b2, stop 20 s. The filter learns b2 only at the stop
  // (its heading error grows during the drive: a lag); the smoother uses the stop for the whole drive.
  constexpr double b1 = 5e-4, b2 = 8e-4;
  Synthetic s;
  s.run(10.0, 0.0, 0.0, b1);
  s.run(30.0, 1.25, 0.0, b2);
  const size_t end_of_drive = s.poses.size() - 1;
  s.run(20.0, 0.0, 0.0, b2);
  const std::vector<CartPose> sm = s.filter.smoothed();
  ASSERT_EQ(sm.size(), s.poses.size());
  const double filtered_err = std::abs(s.poses[end_of_drive].yaw_rad);  // the true heading is 0
  const double smoothed_err = std::abs(sm[end_of_drive].yaw_rad);
  EXPECT_GT(filtered_err, 0.5 * (b2 - b1) * 30.0);  // the filter's lag: most of the bias step integrated
  // The bias is a random walk to the filter: between the stops it most likely went from b1 to b2 gradually (a
  // Brownian bridge), so the smoother takes back about half of the heading error the step caused.
  EXPECT_LT(smoothed_err, 0.6 * filtered_err);
  // Cross-track along the drive: the smoother is better at every 5 s.
  for (size_t i = end_of_drive - 2500; i <= end_of_drive; i += 500) {
    EXPECT_LE(std::abs(sm[i].y_m), std::abs(s.poses[i].y_m) + 1e-4) << i;
  }
  // The end is the filter's own (a smoother's last step is its filtered estimate).
  EXPECT_NEAR(sm.back().x_m, s.poses.back().x_m, 1e-9);
  EXPECT_NEAR(sm.back().yaw_rad, s.poses.back().yaw_rad, 1e-12);
}

TEST(Fused, SmootherIsAtLeastAsAccurateAsTheFilterOnSimulatedRectangles) {
  // Mean over several sessions (one session's smoothed track may be worse by chance).
  double f_sum = 0.0, s_sum = 0.0;
  for (uint64_t seed : {7011, 7012, 7013, 7014}) {
    const SimRun r = runScenario(seed % 2 ? "rectangle_cw" : "rectangle_ccw", seed, calibrated());
    ASSERT_EQ(r.smoothed.size(), r.filtered.size());
    double f2 = 0.0, s2 = 0.0;
    int n = 0;
    for (size_t i = 0; i < r.filtered.size(); ++i) {
      const CartPose& f = r.filtered[i];
      const CartPose& s = r.smoothed[i];
      EXPECT_EQ(f.time_us, s.time_us);
      if (!f.valid) continue;
      EXPECT_TRUE(s.valid);
      const sim::TruthSample& t = truthAt(r.truth, f.time_us);
      f2 += std::pow(f.x_m - t.x_m, 2) + std::pow(f.y_m - t.y_m, 2);
      s2 += std::pow(s.x_m - t.x_m, 2) + std::pow(s.y_m - t.y_m, 2);
      ++n;
    }
    ASSERT_GT(n, 1000);
    f_sum += std::sqrt(f2 / n);
    s_sum += std::sqrt(s2 / n);
  }
  EXPECT_LE(s_sum, f_sum);
}

TEST(Fused, HistoryIsSmallPerStep) {
  Synthetic s;
  s.run(5.0, 0.0, 0.0, 5e-4);
  s.run(60.0, 1.25, 0.1, 5e-4);
  const double per_step = static_cast<double>(s.filter.historyBytes()) / static_cast<double>(s.poses.size());
  // A full RTS step of the 9-state filter is ~2,000 bytes; knots every 25 steps keep the average far below: 207.8
  // bytes measured here (153 with 7 states), bounded 10 % above.
  EXPECT_LT(per_step, 230.0);
}

TEST(Fused, IsARegisteredMethodWithItsSmoothedVariant) {
  const MethodInfo* f = methodByName("fused");
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(static_cast<int>(f->id), 5);
  EXPECT_STREQ(f->channel, "CART_POSE_FUSED");
  EXPECT_FALSE(f->straight_paths_only);
  EXPECT_NE(f->make, nullptr);
  const MethodInfo* s = methodByName("fused_smoothed");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(static_cast<int>(s->id), 6);
  EXPECT_STREQ(s->channel, "CART_POSE_FUSED_SMOOTHED");
  EXPECT_EQ(s->make, nullptr);  // the fused method makes its poses in finish()
}
