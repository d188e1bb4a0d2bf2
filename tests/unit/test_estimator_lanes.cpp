// Each method is time-ordered over its own inputs only (docs/processes.md, Time order, per method): odometry never
// waits for the gyro or mocap, gyro odometry waits for the gyro only up to each encoder instant (and knows from the
// gyro's rate that none is missing), foot never waits for the encoders, and a late input is used and counted. The
// poses of every method stay those of time-ordered processing whatever the interleaving of the streams.
#include "mocart/core/estimator.hpp"
#include "mocart/sim/scenario.hpp"

#include "test_sim_inputs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>

using namespace mocart;

namespace {

int64_t timeOf(const EstimatorInput& in) {
  return std::visit([](const auto& s) { return s.time_us; }, in);
}

/// Each method's poses, in the order they came out.
using ByMethod = std::map<Method, std::vector<CartPose>>;

struct LaneRun {
  ByMethod poses;
  std::vector<WorldMarkers> markers;
  /// For each method, how many pushes after the input with the pose's stamp (of the method's own stream) the pose
  /// came out; the stamp's input is found by time and stream. Not counted in the first 0.2 s of input time, while
  /// the input gate establishes each stream (it holds the first samples until three agree).
  std::map<Method, int64_t> max_pushes_late;
  EstimatorCounters counters;
};

Stream drivingStream(Method m) {
  return m == Method::kFoot || m == Method::kFootRaw ? Stream::kMocap : Stream::kEncoders;
}

LaneRun runLanes(const EstimatorConfig& ec, const std::vector<EstimatorInput>& in) {
  Estimator est(ec);
  LaneRun r;
  std::map<std::pair<int, int64_t>, int64_t> pushed_at;  // (stream, time) -> push index
  int64_t i = 0;
  int64_t first_us = INT64_MAX;
  for (const EstimatorInput& x : in) first_us = std::min(first_us, timeOf(x));
  auto take = [&](const EstimatorOutputs& o) {
    for (const CartPose& p : o.poses) {
      r.poses[p.method].push_back(p);
      const auto it = pushed_at.find({static_cast<int>(drivingStream(p.method)), p.time_us});
      if (it != pushed_at.end() && p.time_us > first_us + 200000)
        r.max_pushes_late[p.method] = std::max(r.max_pushes_late[p.method], i - it->second);
    }
    for (const WorldMarkers& w : o.markers) r.markers.push_back(w);
  };
  for (const EstimatorInput& x : in) {
    pushed_at[{static_cast<int>(x.index()), timeOf(x)}] = i;
    take(est.push(x));
    ++i;
  }
  take(est.flush());
  r.counters = est.counters();
  return r;
}

void expectSamePoses(const std::vector<CartPose>& a, const std::vector<CartPose>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].time_us, b[i].time_us) << what << " pose " << i;
    ASSERT_EQ(a[i].x_m, b[i].x_m) << what << " pose " << i;
    ASSERT_EQ(a[i].y_m, b[i].y_m) << what << " pose " << i;
    ASSERT_EQ(a[i].yaw_rad, b[i].yaw_rad) << what << " pose " << i;
    ASSERT_EQ(a[i].stale_inputs, b[i].stale_inputs) << what << " pose " << i;
  }
}

/// The inputs in time order, with one stream delayed: each of its messages arrives after every other message up to
/// lag_us later.
std::vector<EstimatorInput> delayed(std::vector<EstimatorInput> in, Stream late, int64_t lag_us) {
  std::stable_sort(in.begin(), in.end(), [&](const EstimatorInput& a, const EstimatorInput& b) {
    const int64_t ta = timeOf(a) + (streamOf(a) == late ? lag_us : 0);
    const int64_t tb = timeOf(b) + (streamOf(b) == late ? lag_us : 0);
    return ta < tb;
  });
  return in;
}

EstimatorConfig configFor(const sim::ScenarioConfig& cfg) {
  EstimatorConfig ec;
  ec.wheels = cfg.nominal;
  return ec;
}

}  // namespace

TEST(EstimatorLanes, OdometryAndFootNeverWaitForInputsTheyDoNotUse) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 0);
  const std::vector<EstimatorInput> in = test::simInputs(sc);
  const EstimatorConfig ec = configFor(cfg);
  const LaneRun ordered = runLanes(ec, in);
  // Mocap 100 ms behind (within the 0.2 s window): odom and gyro must not notice; then the encoders 100 ms behind:
  // foot must not notice. 100 ms at 300 messages/s is ~30 pushes.
  const LaneRun mocap_late = runLanes(ec, delayed(in, Stream::kMocap, 100000));
  const LaneRun enc_late = runLanes(ec, delayed(in, Stream::kEncoders, 100000));
  EXPECT_EQ(mocap_late.max_pushes_late.at(Method::kOdom), 0);  // out with the push of its encoder sample
  EXPECT_EQ(enc_late.max_pushes_late.at(Method::kFoot), 0);    // out with the push of its mocap frame
  EXPECT_EQ(enc_late.max_pushes_late.at(Method::kFootRaw), 0);
  // Gyro waits only for the gyro sample ending at the encoder instant (the same stamp at these 100 Hz; it is pushed
  // right after the encoder sample here).
  EXPECT_LE(mocap_late.max_pushes_late.at(Method::kGyro), 1);
  // The fused filter uses mocap: it waits for it (about the 100 ms, i.e. ~20-30 pushes), within the window.
  EXPECT_GE(mocap_late.max_pushes_late.at(Method::kFused), 15);
  // And whatever waited for what, every method's poses are those of time-ordered processing.
  for (const LaneRun* r : {&mocap_late, &enc_late}) {
    for (const auto& [m, poses] : ordered.poses) expectSamePoses(poses, r->poses.at(m), methodName(m));
    ASSERT_EQ(r->markers.size(), ordered.markers.size());
    for (size_t i = 0; i < r->markers.size(); ++i) {
      ASSERT_EQ(r->markers[i].cart.x_m, ordered.markers[i].cart.x_m) << "MARKERS_WORLD " << i;
      ASSERT_EQ(r->markers[i].cart.yaw_rad, ordered.markers[i].cart.yaw_rad) << "MARKERS_WORLD " << i;
    }
    int64_t late = 0;
    for (int64_t v : r->counters.late_processed) late += v;
    EXPECT_EQ(late, 0);
    EXPECT_EQ(r->counters.total_dropped(), 0);
  }
}

namespace {
/// A real cart's rates, made by hand: the gyro at 1000 Hz, 0.37 ms after each millisecond, encoders at 100 Hz on the
/// 10 ms, from 1 s for `instants` + 1 encoder instants, in time order; `turning` varies the gyro's angle and gives
/// the wheels different counts.
std::vector<EstimatorInput> gyro1kHzEncoders100Hz(int64_t instants, bool turning) {
  std::vector<EstimatorInput> in;
  for (int64_t k = 0; k <= instants; ++k) {
    for (int64_t j = 0; j < 10; ++j) {
      GyroSample g;
      g.time_us = 1'000'000 + k * 10000 - 10000 + 370 + j * 1000;
      g.seq = k * 10 + j;
      g.dt_s = 0.001;
      g.delta_angle_rad = turning ? 1e-5 * static_cast<double>(1 + (k % 7)) : 1e-5;
      g.yaw_rate_radps = g.delta_angle_rad / g.dt_s;
      if (g.time_us > 1'000'000) in.emplace_back(g);
    }
    EncoderSample e;
    e.time_us = 1'000'000 + k * 10000;
    e.seq = k;
    e.left_count = k * 20;
    e.right_count = turning ? k * 21 : k * 20;
    in.emplace_back(e);
  }
  std::stable_sort(in.begin(), in.end(), [](const auto& a, const auto& b) { return timeOf(a) < timeOf(b); });
  return in;
}
}  // namespace

TEST(EstimatorLanes, AStreamsRateTellsThatNoMessageIsMissingBeforeTheNext) {
  // Gyro at 1000 Hz, 0.37 ms after each millisecond; encoders at 100 Hz on the 10 ms. When encoder sample k comes,
  // the last gyro sample is 0.63 ms old and the next is due 0.37 ms after the encoder instant: with the gyro's rate
  // known (period_margin 0.05: complete up to 0.95 ms after its last sample) the gyro pose leaves with the encoder
  // sample; with period_margin 1 it waits for that next gyro sample.
  const std::vector<EstimatorInput> in = gyro1kHzEncoders100Hz(200, false);
  EstimatorConfig ec;
  ec.expected = {true, true, false};  // no mocap in this test: the fused method does not wait for it
  const LaneRun predicted = runLanes(ec, in);
  ec.period_margin = 1.0;
  const LaneRun waiting = runLanes(ec, in);
  EXPECT_EQ(predicted.max_pushes_late.at(Method::kGyro), 0);
  EXPECT_EQ(waiting.max_pushes_late.at(Method::kGyro), 1);  // one push later: the gyro sample after the instant
  EXPECT_EQ(predicted.max_pushes_late.at(Method::kOdom), 0);
  EXPECT_EQ(waiting.max_pushes_late.at(Method::kOdom), 0);
  expectSamePoses(predicted.poses.at(Method::kGyro), waiting.poses.at(Method::kGyro), "gyro");
  EXPECT_EQ(predicted.poses.at(Method::kGyro).size(), 201u);
}

TEST(EstimatorLanes, AnInputLaterThanTheWindowIsUsedByItsMethodsAndCounted) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 0);
  const std::vector<EstimatorInput> in = test::simInputs(sc);
  const EstimatorConfig ec = configFor(cfg);
  const LaneRun ordered = runLanes(ec, in);
  // Mocap 0.3 s behind: beyond the fused lane's 0.2 s window, so fused processes encoders without the frames and
  // takes each frame when it comes (its foot speed in the next step).
  const LaneRun late = runLanes(ec, delayed(in, Stream::kMocap, 300000));
  const int64_t frames = static_cast<int64_t>(sc.mocap().size());
  EXPECT_GT(late.counters.late_processed[static_cast<int>(Stream::kMocap)], frames / 2);
  EXPECT_EQ(late.counters.processed[static_cast<int>(Stream::kMocap)], frames);  // none lost
  EXPECT_EQ(late.counters.total_dropped(), 0);
  // The methods without mocap, and foot (mocap only), are untouched; fused still gives every pose, near the ordered.
  for (Method m : {Method::kOdom, Method::kGyro, Method::kFoot, Method::kFootRaw})
    expectSamePoses(ordered.poses.at(m), late.poses.at(m), methodName(m));
  ASSERT_EQ(late.poses.at(Method::kFused).size(), ordered.poses.at(Method::kFused).size());
  const CartPose& a = ordered.poses.at(Method::kFused).back();
  const CartPose& b = late.poses.at(Method::kFused).back();
  EXPECT_NEAR(a.x_m, b.x_m, 0.05);  // m, over 20 m: a frame's speed one 10 ms step later
}

TEST(EstimatorLanes, APoseFlagsOnlyItsOwnInputsAsStale) {
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 0);
  Estimator est(configFor(cfg));
  std::map<Method, CartPose> last;
  for (const auto& x : test::simInputs(sc)) {
    if (std::holds_alternative<MocapFrame>(x) && timeOf(x) > 10'000'000) continue;  // mocap goes silent at 10 s
    for (const auto& p : est.push(x).poses) last[p.method] = p;
  }
  EXPECT_EQ(last.at(Method::kOdom).stale_inputs, 0);
  EXPECT_EQ(last.at(Method::kGyro).stale_inputs, 0);
  EXPECT_EQ(last.at(Method::kFused).stale_inputs, input(Stream::kMocap).stale_bit);
  EXPECT_GT(last.at(Method::kGyro).x_m, 15.0);  // gyro odometry carries on at once, not after the window
}

namespace {
/// The live estimator's lazy gyro (docs/processes.md, Reading the bus): gyro samples are held back and pushed only
/// before the next other input, or at once while the estimator waits for the gyro alone (Estimator::waitingFor).
/// Returns the poses and how many gyro samples were pushed because of a wait.
LaneRun runLazyGyro(const EstimatorConfig& ec, const std::vector<EstimatorInput>& in, int64_t* woken) {
  Estimator est(ec);
  LaneRun r;
  std::vector<EstimatorInput> held;
  auto take = [&](const EstimatorOutputs& o) {
    for (const CartPose& p : o.poses) r.poses[p.method].push_back(p);
    for (const WorldMarkers& w : o.markers) r.markers.push_back(w);
  };
  auto flushHeld = [&] {
    for (const auto& g : held) take(est.push(g));
    held.clear();
  };
  *woken = 0;
  for (const EstimatorInput& x : in) {
    if (static_cast<Stream>(x.index()) == Stream::kGyro) {
      if (est.waitingFor(Stream::kGyro)) {
        ++*woken;
        flushHeld();
        take(est.push(x));
      } else {
        held.push_back(x);
      }
      continue;
    }
    flushHeld();  // the gyro's socket is read first at every wake-up
    take(est.push(x));
  }
  flushHeld();
  take(est.flush());
  r.counters = est.counters();
  return r;
}
}  // namespace

TEST(EstimatorLanes, TheGyroReadLazilyGivesTheSamePosesAndWakesOnlyWhenWaitedFor) {
  // Real rates (gyro 1000 Hz at +0.37 ms, encoders 100 Hz): the gyro's rate says it is complete at each encoder
  // instant, so no pose ever waits for the gyro alone: the estimator is never woken for a gyro sample once the
  // streams are established (the gate holds the first samples of each).
  const std::vector<EstimatorInput> in = gyro1kHzEncoders100Hz(300, true);
  EstimatorConfig ec;
  ec.expected = {true, true, false};
  const LaneRun ordered = runLanes(ec, in);
  int64_t woken = 0;
  const LaneRun lazy = runLazyGyro(ec, in, &woken);
  for (const auto& [m, poses] : ordered.poses) expectSamePoses(poses, lazy.poses.at(m), methodName(m));
  EXPECT_EQ(lazy.poses.at(Method::kGyro).size(), 301u);
  EXPECT_LE(woken, 40);  // only while the gate establishes the streams (its first samples), out of 3,000
  int64_t late = 0;
  for (int64_t v : lazy.counters.late_processed) late += v;
  EXPECT_EQ(late, 0);
  // Without the rate (period_margin 1) each encoder instant waits for the gyro sample after it: one wake-up each.
  ec.period_margin = 1.0;
  const LaneRun lazy_waiting = runLazyGyro(ec, in, &woken);
  EXPECT_GE(woken, 290);
  EXPECT_LE(woken, 340);
  expectSamePoses(ordered.poses.at(Method::kGyro), lazy_waiting.poses.at(Method::kGyro), "gyro, period_margin 1");

  // Every sensor at 100 Hz on the same instants (the default simulation), the gyro sample pushed after the encoder
  // sample of its instant: the gyro pose waits for the gyro alone at every instant, so every gyro sample wakes it,
  // and the poses are again those of time-ordered processing.
  const auto cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc(cfg, 5, 0);
  const std::vector<EstimatorInput> sim_in = test::simInputs(sc);
  const EstimatorConfig sec = configFor(cfg);
  const LaneRun sim_ordered = runLanes(sec, sim_in);
  const LaneRun sim_lazy = runLazyGyro(sec, sim_in, &woken);
  for (const auto& [m, poses] : sim_ordered.poses) expectSamePoses(poses, sim_lazy.poses.at(m), methodName(m));
  ASSERT_EQ(sim_lazy.markers.size(), sim_ordered.markers.size());
  int64_t gyros = 0;
  for (const auto& x : sim_in) gyros += static_cast<Stream>(x.index()) == Stream::kGyro ? 1 : 0;
  EXPECT_GE(woken, gyros * 9 / 10);
  EXPECT_EQ(sim_lazy.counters.total_dropped(), 0);
}
