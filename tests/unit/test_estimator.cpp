// The whole estimator: time ordering, duplicates, late and silent inputs, and the paper's protocol as a
// regression (the simulation's defaults put the paper's methods where the paper's did).
#include "mocart/core/estimator.hpp"
#include "mocart/core/metrics.hpp"
#include "mocart/core/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>

using namespace mocart;

namespace {

struct RunResult {
  CartPose odom, gyro, foot, foot_raw;
  std::vector<CartPose> all;
  sim::TruthSample truth;
  double length = 0;
};

std::vector<EstimatorInput> inputs(const sim::Scenario& sc) {
  std::vector<std::pair<int64_t, EstimatorInput>> v;
  for (auto& e : sc.encoders()) v.push_back({e.time_us, e});
  for (auto& e : sc.gyro()) v.push_back({e.time_us, e});
  for (auto& e : sc.mocap()) v.push_back({e.time_us, e});
  std::stable_sort(v.begin(), v.end(), [](auto& a, auto& b) { return a.first < b.first; });
  std::vector<EstimatorInput> out;
  for (auto& x : v) out.push_back(std::move(x.second));
  return out;
}

RunResult runAll(Estimator& est, const std::vector<EstimatorInput>& in) {
  RunResult r;
  auto take = [&](const EstimatorOutputs& o) {
    for (const auto& p : o.poses) {
      r.all.push_back(p);
      if (p.method == Method::kOdom) r.odom = p;
      if (p.method == Method::kGyro) r.gyro = p;
      if (p.method == Method::kFoot) r.foot = p;
      if (p.method == Method::kFootRaw) r.foot_raw = p;
    }
  };
  for (const auto& x : in) take(est.push(x));
  take(est.flush());
  return r;
}

RunResult runScenario(const std::string& name, uint64_t seed) {
  const auto cfg = sim::namedScenario(name);
  sim::Scenario sc(cfg, seed, 1700000000000000);
  EstimatorConfig ec;
  ec.wheels = cfg.nominal;
  Estimator est(ec);
  RunResult r = runAll(est, inputs(sc));
  r.truth = sc.truth().back();
  r.length = sc.path().length();
  return r;
}

bool samePoses(const std::vector<CartPose>& a, const std::vector<CartPose>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].time_us != b[i].time_us || a[i].method != b[i].method || a[i].x_m != b[i].x_m ||
        a[i].y_m != b[i].y_m || a[i].yaw_rad != b[i].yaw_rad)
      return false;
  }
  return true;
}

}  // namespace

TEST(Estimator, ArrivalOrderWithinTheWindowDoesNotChangeTheResult) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 0);
  auto in = inputs(sc);
  EstimatorConfig ec;
  ec.wheels = cfg.nominal;
  Estimator a(ec), b(ec);
  const RunResult ra = runAll(a, in);
  // Reverse blocks of 6 messages: inputs interleave differently and, within one input, neighbours swap
  // (a few ms late or early), as datagrams from separate processes may arrive.
  // (The first message of each input defines where that input starts, so the first block stays in order.)
  for (size_t i = 6; i + 6 <= in.size(); i += 6) std::reverse(in.begin() + static_cast<long>(i), in.begin() + static_cast<long>(i + 6));
  const RunResult rb = runAll(b, in);
  EXPECT_TRUE(samePoses(ra.all, rb.all));
  EXPECT_EQ(b.counters().total_dropped(), 0);
  EXPECT_EQ(b.counters().late_processed[0] + b.counters().late_processed[1] + b.counters().late_processed[2], 0);
}

TEST(Estimator, DuplicatesAndStaleMessagesAreCountedNotUsed) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 0);
  const auto in = inputs(sc);
  EstimatorConfig ec;
  ec.wheels = cfg.nominal;
  Estimator ref(ec), est(ec);
  const RunResult r0 = runAll(ref, in);
  std::vector<EstimatorInput> noisy;
  int64_t extra = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    noisy.push_back(in[i]);
    if (i % 100 == 0) noisy.push_back(in[i]), ++extra;                       // a duplicate
    if (i > 200 && i % 100 == 50) noisy.push_back(in[i - 150]), ++extra;     // an old message long after its time
  }
  const RunResult r = runAll(est, noisy);
  EXPECT_EQ(est.counters().total_dropped(), extra);
  EXPECT_TRUE(samePoses(r0.all, r.all));  // nothing of them was used
}

TEST(Estimator, ALostMessageIsCountedAndWaitedForOnlyForTheWindow) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 0);
  auto in = inputs(sc);
  EstimatorConfig ec;
  ec.wheels = cfg.nominal;
  Estimator est(ec);
  in.erase(in.begin() + 3000);  // one message lost on the way
  int64_t max_held = 0;
  for (const auto& x : in) {
    est.push(x);
    max_held = std::max<int64_t>(max_held, static_cast<int64_t>(est.held()));
  }
  est.flush();
  int64_t gaps = 0;
  for (int64_t g : est.counters().seq_gaps) gaps += g;
  EXPECT_EQ(gaps, 1);
  // 0.2 s window at 300 messages/s: at most ~60 messages wait for the lost one.
  EXPECT_LE(max_held, 70);
}

TEST(Estimator, ASilentGyroIsFlaggedStale) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 0);
  EstimatorConfig ec;
  ec.wheels = cfg.nominal;
  Estimator est(ec);
  CartPose last;
  for (const auto& x : inputs(sc)) {
    const bool gyro = std::holds_alternative<GyroSample>(x);
    if (gyro && std::get<GyroSample>(x).time_us > 10000000) continue;  // the gyro goes silent at 10 s
    for (const auto& p : est.push(x).poses) {
      if (p.method == Method::kOdom) last = p;
    }
  }
  EXPECT_EQ(last.stale_inputs, kStaleGyro);
  EXPECT_GT(last.x_m, 15.0);  // odometry carries on
}

TEST(Estimator, BadValuesAreCounted) {
  EstimatorConfig ec;
  ec.expected = {false, true, false};
  Estimator est(ec);
  EncoderSample e;
  e.time_us = 1000;
  e.flags = 1;  // left counter fault
  est.push(e);
  est.flush();
  EXPECT_EQ(est.counters().bad_values, 1);
}

// The protocol regression: the paper's protocol on fixed seeds; tolerances bracket the paper's figures.
TEST(PaperProtocol, StraightWalksLandNearThePapersFootReferencedFigures) {
  std::vector<double> raw, kf, odom;
  for (uint64_t seed = 1001; seed <= 1020; ++seed) {
    const RunResult r = runScenario("straight_20m", seed);
    raw.push_back(std::abs(forwardErrorPct(r.foot_raw.distance_m, r.truth.distance_m)));
    kf.push_back(std::abs(forwardErrorPct(r.foot.distance_m, r.truth.distance_m)));
    odom.push_back(forwardErrorPct(r.odom.distance_m, r.truth.distance_m));
  }
  // Paper: 3.8 % raw, 2.7 % with the Kalman filter (N = 20).
  EXPECT_NEAR(stats(raw).mean, 3.8, 0.8);
  EXPECT_NEAR(stats(kf).mean, 2.7, 0.5);
  EXPECT_LT(stats(kf).mean, stats(raw).mean);
  // The simulated mean wheel diameter is 0.1 % small: odometry overestimates straight distance by ~0.1 %.
  EXPECT_NEAR(stats(odom).mean, 0.1, 0.03);
}

TEST(PaperProtocol, LoopsLandNearThePapersOdometryFigures) {
  std::vector<double> ro, rg, ho, hg;
  for (uint64_t i = 1; i <= 5; ++i) {
    for (const char* name : {"rectangle_cw", "rectangle_ccw"}) {
      const RunResult r = runScenario(name, (std::string(name) == "rectangle_cw" ? 2000 : 3000) + i);
      ro.push_back(returnPositionErrorPct({r.odom.x_m, r.odom.y_m}, {r.truth.x_m, r.truth.y_m}, r.length));
      rg.push_back(returnPositionErrorPct({r.gyro.x_m, r.gyro.y_m}, {r.truth.x_m, r.truth.y_m}, r.length));
      ho.push_back(absHeadingErrorDeg(r.odom.yaw_rad, r.truth.yaw_rad));
      hg.push_back(absHeadingErrorDeg(r.gyro.yaw_rad, r.truth.yaw_rad));
    }
  }
  // Paper (N = 10): 1.7 % (0.62) and 0.3 % (0.16); 10 deg (4.07) and 1.7 deg (1.19).
  EXPECT_NEAR(stats(ro).mean, 1.7, 0.7);
  EXPECT_NEAR(stats(rg).mean, 0.3, 0.15);
  EXPECT_NEAR(stats(ho).mean, 10.0, 4.0);
  EXPECT_NEAR(stats(hg).mean, 1.7, 0.8);
  EXPECT_LT(stats(rg).mean * 3, stats(ro).mean);  // the gyro's advantage
}
