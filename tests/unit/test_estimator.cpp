// The whole estimator: time ordering, duplicates, late and silent inputs, and the paper's protocol as a
// regression (the simulation's defaults put the paper's methods where the paper's did).
#include "mocart/analysis/metrics.hpp"
#include "mocart/core/estimator.hpp"
#include "mocart/sim/scenario.hpp"

#include "test_sim_inputs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

using namespace mocart;

namespace {

struct RunResult {
  CartPose odom, gyro, foot, foot_raw;
  std::vector<CartPose> all;
  sim::TruthSample truth;
  double length = 0;
  size_t session_start = 0;  ///< index in all of the first pose of the last session the estimator started
};

std::vector<EstimatorInput> inputs(const sim::Scenario& sc) { return test::simInputs(sc); }

RunResult runAll(Estimator& est, const std::vector<EstimatorInput>& in) {
  RunResult r;
  auto take = [&](const EstimatorOutputs& o) {
    if (o.session_start) r.session_start = r.all.size() + o.session_start->poses;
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

/// The same poses for every method, in the same order per method (methods time-ordered over different inputs give
/// their poses in different interleavings).
bool samePoses(std::vector<CartPose> a, std::vector<CartPose> b) {
  if (a.size() != b.size()) return false;
  const auto byMethod = [](const CartPose& p, const CartPose& q) { return p.method < q.method; };
  std::stable_sort(a.begin(), a.end(), byMethod);
  std::stable_sort(b.begin(), b.end(), byMethod);
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].time_us != b[i].time_us || a[i].method != b[i].method || a[i].x_m != b[i].x_m || a[i].y_m != b[i].y_m ||
        a[i].yaw_rad != b[i].yaw_rad)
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
  for (size_t i = 6; i + 6 <= in.size(); i += 6)
    std::reverse(in.begin() + static_cast<long>(i), in.begin() + static_cast<long>(i + 6));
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
    if (i % 100 == 0) noisy.push_back(in[i]), ++extra;                    // a duplicate
    if (i > 200 && i % 100 == 50) noisy.push_back(in[i - 150]), ++extra;  // an old message long after its time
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

TEST(Estimator, ASilentGyroIsFlaggedStaleByTheMethodsThatUseIt) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 0);
  EstimatorConfig ec;
  ec.wheels = cfg.nominal;
  Estimator est(ec);
  CartPose last, odom;
  for (const auto& x : inputs(sc)) {
    const bool gyro = std::holds_alternative<GyroSample>(x);
    if (gyro && std::get<GyroSample>(x).time_us > 10000000) continue;  // the gyro goes silent at 10 s
    for (const auto& p : est.push(x).poses) {
      if (p.method == Method::kGyro) last = p;
      if (p.method == Method::kOdom) odom = p;
    }
  }
  EXPECT_EQ(last.stale_inputs, input(Stream::kGyro).stale_bit);
  EXPECT_GT(last.x_m, 15.0);        // gyro odometry carries on (a window behind)
  EXPECT_EQ(odom.stale_inputs, 0);  // odometry does not use the gyro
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

// Hostile inputs: a burst of junk before, or in the middle of, a clean session changes nothing of its poses.
namespace {
std::vector<EstimatorInput> junkBurst(int64_t near_us) {
  std::vector<EstimatorInput> j;
  EncoderSample e;
  e.time_us = 1000000000000000000LL;  // 10^18 us
  e.seq = 6943070277882193460LL;
  e.left_count = e.right_count = std::numeric_limits<int64_t>::max();
  j.push_back(e);
  e.time_us = std::numeric_limits<int64_t>::min();
  e.seq = std::numeric_limits<int64_t>::min();
  e.left_count = std::numeric_limits<int64_t>::min();
  j.push_back(e);
  e.time_us = std::numeric_limits<int64_t>::max();
  e.seq = std::numeric_limits<int64_t>::max();
  j.push_back(e);
  GyroSample g;
  g.time_us = near_us;  // a plausible stamp with an absurd sequence number and values
  g.seq = -1000000;
  g.yaw_rate_radps = std::numeric_limits<double>::infinity();
  g.delta_angle_rad = kNaN;
  g.dt_s = 0.01;
  j.push_back(g);
  g.time_us = near_us + 5000;
  g.seq = 1LL << 60;
  g.yaw_rate_radps = 1e300;
  j.push_back(g);
  MocapFrame f;
  f.time_us = -near_us;
  f.seq = 123456789;
  Marker m;
  m.label = std::string(6000, 'x');
  m.visible = true;
  m.p_m = Eigen::Vector3d(1e308, -1e308, 0);
  f.markers.assign(40, m);
  j.push_back(f);
  f.time_us = near_us + 3600000000LL;  // an hour ahead
  f.seq = 7;
  j.push_back(f);
  return j;
}
EstimatorConfig configFor(const sim::ScenarioConfig& cfg) {
  EstimatorConfig ec;
  ec.wheels = cfg.nominal;
  return ec;
}
}  // namespace

TEST(HostileInput, JunkBeforeTheSessionChangesNothing) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 1700000000000000);
  const auto in = inputs(sc);
  Estimator clean(configFor(cfg)), est(configFor(cfg));
  const RunResult r0 = runAll(clean, in);
  std::vector<EstimatorInput> hostile = junkBurst(1700000000000000);
  hostile.insert(hostile.end(), in.begin(), in.end());
  const RunResult r = runAll(est, hostile);
  EXPECT_TRUE(samePoses(r0.all, r.all));
  EXPECT_EQ(r.all.size(), 5u * 2505u);  // odom, gyro, fused per encoder sample; foot, foot_raw per frame
  const EstimatorCounters c = est.counters();
  // All seven junk samples held and dropped; none counted as a gap, a restart or a jump.
  EXPECT_EQ(c.quarantined[0] + c.quarantined[1] + c.quarantined[2], 7);
  EXPECT_EQ(c.seq_gaps[0] + c.seq_gaps[1] + c.seq_gaps[2], 0);
  EXPECT_EQ(c.restarts[0] + c.restarts[1] + c.restarts[2], 0);
  EXPECT_EQ(c.time_jumps, 0);
}

TEST(HostileInput, JunkInTheMiddleChangesNothing) {
  const auto cfg = sim::namedScenario("rectangle_cw");
  sim::Scenario sc(cfg, 2001, 1700000000000000);
  const auto in = inputs(sc);
  Estimator clean(configFor(cfg)), est(configFor(cfg));
  const RunResult r0 = runAll(clean, in);
  std::vector<EstimatorInput> hostile(in.begin(), in.begin() + 20000);
  const int64_t t_mid = std::visit([](const auto& x) { return x.time_us; }, in[20000]);
  for (const auto& j : junkBurst(t_mid)) hostile.push_back(j);
  hostile.insert(hostile.end(), in.begin() + 20000, in.end());
  const RunResult r = runAll(est, hostile);
  EXPECT_TRUE(samePoses(r0.all, r.all));
  const EstimatorCounters c = est.counters();
  EXPECT_EQ(c.quarantined[0] + c.quarantined[1] + c.quarantined[2], 7);
  EXPECT_EQ(c.seq_gaps[0] + c.seq_gaps[1] + c.seq_gaps[2], 0);
  EXPECT_EQ(c.bad_values, 0);  // quarantined before their values were looked at
}

TEST(HostileInput, ASensorRestartIsResynchronisedNotAGap) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 1700000000000000);
  const auto in = inputs(sc);
  Estimator clean(configFor(cfg)), est(configFor(cfg));
  const RunResult r0 = runAll(clean, in);
  // From the middle on, the gyro and the mocap number their messages from zero again (a driver restarted).
  std::vector<EstimatorInput> renumbered = in;
  int64_t g0 = -1, m0 = -1;
  for (size_t i = renumbered.size() / 2; i < renumbered.size(); ++i) {
    if (auto* g = std::get_if<GyroSample>(&renumbered[i])) {
      if (g0 < 0) g0 = g->seq;
      g->seq -= g0;
    }
    if (auto* f = std::get_if<MocapFrame>(&renumbered[i])) {
      if (m0 < 0) m0 = f->seq;
      f->seq = f->seq - m0 + 5000000;  // far ahead: a new numbering too
    }
  }
  const RunResult r = runAll(est, renumbered);
  EXPECT_TRUE(samePoses(r0.all, r.all));  // held until confirmed, then used: nothing lost
  const EstimatorCounters c = est.counters();
  EXPECT_EQ(c.restarts[int(Stream::kGyro)], 1);
  EXPECT_EQ(c.restarts[int(Stream::kMocap)], 1);
  EXPECT_EQ(c.seq_gaps[0] + c.seq_gaps[1] + c.seq_gaps[2], 0);
  EXPECT_EQ(c.quarantined[0] + c.quarantined[1] + c.quarantined[2], 0);
}

TEST(HostileInput, EveryInputJumpingInTimeTogetherIsFollowed) {
  // Every input falls silent and comes back 60 s later (a paused recording replayed, a network outage).
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 1700000000000000);
  auto in = inputs(sc);
  const size_t half = in.size() / 2;
  for (size_t i = half; i < in.size(); ++i) std::visit([](auto& x) { x.time_us += 60000000; }, in[i]);
  Estimator est(configFor(cfg));
  const RunResult r = runAll(est, in);
  const EstimatorCounters c = est.counters();
  EXPECT_EQ(c.time_jumps, 1);
  EXPECT_EQ(c.new_sessions, 0);  // the numbering went on: the same session, its clock moved
  EXPECT_EQ(c.quarantined[0] + c.quarantined[1] + c.quarantined[2], 0);
  EXPECT_EQ(r.all.size(), 5u * 2505u);  // every input used (odom, gyro, fused per encoder sample; 2 foot per frame)
  // The path is the same; only the time stamps of the second half moved.
  Estimator clean(configFor(cfg));
  const RunResult r0 = runAll(clean, inputs(sc));
  EXPECT_NEAR(r.odom.distance_m, r0.odom.distance_m, 1e-9);
}

namespace {
/// The poses of the last session r's estimator started.
std::vector<CartPose> lastSession(const RunResult& r) {
  return {r.all.begin() + static_cast<std::ptrdiff_t>(r.session_start), r.all.end()};
}
}  // namespace

TEST(HostileInput, ACleanSessionAfterAnotherIsANewSessionFromZero) {
  // A rectangle, then (an hour later, every driver numbering from zero again) a straight 20 m session on the same
  // estimator: the second session's poses are a fresh estimator's, its gyro method valid after its own standstill.
  const auto cfg_a = sim::namedScenario("rectangle_cw"), cfg_b = sim::namedScenario("straight_20m");
  const int64_t t_a = 1700000000000000, t_b = t_a + 3600000000LL;
  sim::Scenario a(cfg_a, 11, t_a), b(cfg_b, 5, t_b);
  std::vector<EstimatorInput> both = inputs(a);
  const auto in_b = inputs(b);
  both.insert(both.end(), in_b.begin(), in_b.end());
  Estimator fresh(configFor(cfg_b)), est(configFor(cfg_b));
  const RunResult r0 = runAll(fresh, in_b);
  const RunResult r = runAll(est, both);
  EXPECT_TRUE(samePoses(r0.all, lastSession(r)));
  EXPECT_TRUE(r.gyro.valid);
  EXPECT_EQ(est.counters().new_sessions, 1);
}

TEST(HostileInput, AFloodOfStaleCopiesBeforeACleanSessionIsForgotten) {
  // Copies of another session's inputs in random order, some changed (the bus fuzzer's replays and bit flips): they
  // establish the streams and drive the methods anywhere; the clean session after them starts from zero.
  const auto cfg_a = sim::namedScenario("rectangle_cw"), cfg_b = sim::namedScenario("straight_20m");
  const int64_t t_a = 1700000000000000, t_b = t_a + 3600000000LL;
  sim::Scenario a(cfg_a, 11, t_a), b(cfg_b, 5, t_b);
  const auto in_a = inputs(a), in_b = inputs(b);
  std::mt19937_64 rng(3);
  std::vector<EstimatorInput> junk;
  for (int i = 0; i < 60000; ++i) {
    EstimatorInput x = in_a[rng() % in_a.size()];
    if (rng() % 3 == 0) std::visit([&rng](auto& s) { s.seq ^= int64_t{1} << (rng() % 40); }, x);
    if (rng() % 3 == 0) std::visit([&rng](auto& s) { s.time_us ^= int64_t{1} << (rng() % 40); }, x);
    junk.push_back(std::move(x));
  }
  junk.insert(junk.end(), in_b.begin(), in_b.end());
  Estimator fresh(configFor(cfg_b)), est(configFor(cfg_b));
  const RunResult r0 = runAll(fresh, in_b);
  const RunResult r = runAll(est, junk);
  EXPECT_TRUE(samePoses(r0.all, lastSession(r)));
  EXPECT_TRUE(r.gyro.valid);
  EXPECT_NEAR(r.odom.distance_m, r0.odom.distance_m, 1e-9);
  EXPECT_GE(est.counters().new_sessions, 1);
}

TEST(HostileInput, AbsurdValuesAreCountedAndAnUnflaggedCounterResetIsRebased) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 1700000000000000);
  auto in = inputs(sc);
  Estimator clean(configFor(cfg));
  const RunResult r0 = runAll(clean, in);
  // One encoder sample with wild counts, then the counter resets to zero at 10 s without a flag.
  int64_t left0 = -1, right0 = -1;
  bool wild_done = false;
  for (auto& x : in) {
    auto* e = std::get_if<EncoderSample>(&x);
    if (!e) continue;
    if (!wild_done && e->time_us > 1700000000000000 + 5000000) {
      e->left_count += 1LL << 40;
      wild_done = true;
    } else if (e->time_us > 1700000000000000 + 10000000) {
      if (left0 < 0) left0 = e->left_count, right0 = e->right_count;
      e->left_count -= left0;
      e->right_count -= right0;
    }
  }
  Estimator est(configFor(cfg));
  const RunResult r = runAll(est, in);
  const EstimatorCounters c = est.counters();
  // The wild sample and the first rebase_after (3) after the reset are rejected; the third re-bases.
  EXPECT_EQ(c.bad_values, 1 + 3);
  EXPECT_EQ(c.encoder_rebases, 1);
  // Distance lost across the reset: the three rejected intervals (about 30 ms of walking at ~1.3 m/s), < 0.1 m.
  EXPECT_GT(r.odom.distance_m, r0.odom.distance_m - 0.1);
  EXPECT_LE(r.odom.distance_m, r0.odom.distance_m + 1e-9);
}

// The protocol regression: the paper's protocol on the main job's fixed seeds (docs/simulation.md), asserting the
// figures this code achieves on them, so that a regression of a few per cent fails.
//
// Why a 2 % relative tolerance: the simulation is seeded, so the same seeds give the same figures to the last bit;
// the spread that could justify a tolerance is how much a figure moves with the seed set. Measured on 20 other
// disjoint seed sets of the same sizes (straight: 20 walks of seeds k*1000+100001..+100020; loops: 5 CW of seeds
// k*1000+200001..+200005 and 5 CCW of k*1000+300001..+300005, k = 1..20), three sd of the set mean are 8.5-66 % of
// each figure (per figure below): a tolerance that wide would let any regression of a few per cent through. So the
// fixed seeds are what fixes each figure, and it is asserted to 2 % of itself. A change that is meant to move a
// figure updates it here and says why.
namespace {

constexpr double kFixedSeedsRelTol = 0.02;

struct StraightFigures {
  double raw_pct, kf_pct, odom_pct;
};
StraightFigures straightFigures() {
  std::vector<double> raw, kf, odom;
  for (uint64_t seed = 1001; seed <= 1020; ++seed) {
    const RunResult r = runScenario("straight_20m", seed);
    raw.push_back(std::abs(forwardErrorPct(r.foot_raw.distance_m, r.truth.distance_m)));
    kf.push_back(std::abs(forwardErrorPct(r.foot.distance_m, r.truth.distance_m)));
    odom.push_back(forwardErrorPct(r.odom.distance_m, r.truth.distance_m));
  }
  return {stats(raw).mean, stats(kf).mean, stats(odom).mean};
}

struct LoopFigures {
  double odom_return_pct, gyro_return_pct, odom_heading_deg, gyro_heading_deg;
};
LoopFigures loopFigures() {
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
  return {stats(ro).mean, stats(rg).mean, stats(ho).mean, stats(hg).mean};
}

void expectFigure(double achieved, double figure, const char* what) {
  EXPECT_NEAR(achieved, figure, kFixedSeedsRelTol * figure) << what << " (the fixed seeds' figure " << figure << ")";
}

}  // namespace

TEST(PaperProtocol, StraightWalksGiveTheirFiguresOnTheFixedSeeds) {
  const StraightFigures f = straightFigures();
  // Paper: 3.8 % raw, 2.7 % with the Kalman filter (N = 20; no sd reported). Raw Eq. 1-2 is the paper's method on the
  // paper's error models and lands near the paper. The filter beats the paper (goal: at most 2.0 %): it measures
  // only planted feet and leaves the sliding early stance out (docs/foot.md); a filter that measured the landing foot
  // would be back near 2.7 %. Across seed sets (set mean, sd): raw 3.62 (0.32) %, filter 0.83 (0.089) %.
  expectFigure(f.raw_pct, 4.087, "foot_raw mean |forward error| %");
  // 0.6678 since c4a7c56 (running feet planted: the spread limit grows with the foot's speed), 0.6747 before.
  expectFigure(f.kf_pct, 0.6678, "foot (Kalman filter) mean |forward error| %");
  EXPECT_LE(f.kf_pct, 2.0);  // the goal
  EXPECT_LT(f.kf_pct, f.raw_pct);
  // The simulated mean wheel diameter is 0.1 % small: odometry overestimates straight distance by ~0.1 %. Across seed
  // sets: 0.0999 (0.0028) %, the least seed-dependent figure here (3 sd = 8.5 % of it).
  expectFigure(f.odom_pct, 0.09811, "odom mean forward error %");
}

TEST(PaperProtocol, LoopsGiveTheirFiguresOnTheFixedSeeds) {
  const LoopFigures f = loopFigures();
  // Paper (N = 10): 1.7 % (sd 0.62) and 0.3 % (0.16); 10 deg (4.07) and 1.7 deg (1.19). Across seed sets (set mean,
  // sd): 1.81 (0.13) %, 0.249 (0.044) %, 10.80 (0.71) deg, 1.47 (0.32) deg.
  expectFigure(f.odom_return_pct, 1.709, "odom mean return error %");
  expectFigure(f.gyro_return_pct, 0.2580, "gyro mean return error %");
  expectFigure(f.odom_heading_deg, 11.06, "odom mean |heading error| deg");
  expectFigure(f.gyro_heading_deg, 1.458, "gyro mean |heading error| deg");
  EXPECT_LT(f.gyro_return_pct * 3, f.odom_return_pct);  // the gyro's advantage
}

// The reproduction of the paper, for a reader: each loop figure within the paper's reported sd of the paper's mean
// (the figures above are the regression; this says the simulation still stands where the paper did).
TEST(PaperProtocol, LoopsAreWithinThePapersSdOfThePapersMeans) {
  const LoopFigures f = loopFigures();
  EXPECT_NEAR(f.odom_return_pct, 1.7, 0.62);
  EXPECT_NEAR(f.gyro_return_pct, 0.3, 0.16);
  EXPECT_NEAR(f.odom_heading_deg, 10.0, 4.07);
  EXPECT_NEAR(f.gyro_heading_deg, 1.7, 1.19);
}
