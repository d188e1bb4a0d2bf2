// The foot-referenced method on gaits: a recording that starts mid-stride with the swing foot lower, the simulated
// running gait's flight phases, and the smoother's lag on the simulated walks and runs.
#include "mocart/core/foot_reference.hpp"
#include "mocart/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace mocart;

namespace {

// Both feet as three rigid markers (heel, instep, toe) at world x = x_m, lifted by lift_m; the cart at world x cart_x.
MocapFrame twoFeet(double t, double cart_x, double left_x, double left_lift, double right_x, double right_lift) {
  MocapFrame f;
  f.time_us = static_cast<int64_t>(std::llround(t * 1e6));
  const char* names[2][3] = {{"L_HEEL", "L_INSTEP", "L_TOE"}, {"R_HEEL", "R_INSTEP", "R_TOE"}};
  const double offs[] = {-0.06, 0.06, 0.16}, zs[] = {0.035, 0.07, 0.025};
  for (int side = 0; side < 2; ++side) {
    for (int i = 0; i < 3; ++i) {
      Marker m;
      m.label = names[side][i];
      m.visible = true;
      const double x = side == 0 ? left_x : right_x, lift = side == 0 ? left_lift : right_lift;
      m.p_m = {x + offs[i] - cart_x, side == 0 ? 0.1 : -0.1, zs[i] + lift};
      f.markers.push_back(m);
    }
  }
  return f;
}

struct SimRun {
  std::vector<double> t_s, true_mps, true_m, filt_mps, filt_m, smooth_mps, smooth_m;
  std::vector<int8_t> true_stance;
};

SimRun runSim(const std::string& scenario, uint64_t seed) {
  const sim::Scenario sc(sim::namedScenario(scenario), seed, 0);
  const auto frames = sc.mocap();
  const auto truth = sc.truth();  // same rate and instants as the mocap frames (100 Hz)
  FootReferenced fr{FootConfig{}};
  fr.recordHistory(frames.size());
  SimRun r;
  for (size_t k = 0; k < frames.size() && k < truth.size(); ++k) {
    fr.update(frames[k]);
    r.t_s.push_back(1e-6 * static_cast<double>(frames[k].time_us));
    r.true_mps.push_back(truth[k].speed_mps);
    r.true_m.push_back(truth[k].distance_m);
    r.true_stance.push_back(truth[k].stance);
    r.filt_mps.push_back(fr.filteredPose().forward_speed_mps);
    r.filt_m.push_back(fr.filteredPose().distance_m);
  }
  for (const FootSmoothedStep& s : fr.smoothed()) {
    r.smooth_mps.push_back(s.speed_mps);
    r.smooth_m.push_back(s.distance_m);
  }
  return r;
}

// The shift (s) of the estimate against the truth that fits best (least squares over the moving part): positive when
// the estimate lags.
double lagS(const std::vector<double>& est, const std::vector<double>& truth, double dt_s) {
  constexpr int kMaxShift = 30;  // frames
  double best = 1e300;
  int best_shift = 0;
  for (int shift = -kMaxShift; shift <= kMaxShift; ++shift) {
    double sum = 0;
    for (size_t k = kMaxShift; k + kMaxShift < truth.size(); ++k) {
      if (truth[k] < 0.2) continue;
      const double d = est[k] - truth[static_cast<size_t>(static_cast<long>(k) - shift)];
      sum += d * d;
    }
    if (sum < best) best = sum, best_shift = shift;
  }
  return best_shift * dt_s;
}

}  // namespace

// The recording starts mid-stride: the right foot is in early swing, 1 cm lower than the left (stance) foot and
// moving forward at 3 m/s in the world while it rises; the left foot stands. The cart moves at 1.2 m/s. The filter
// must start on, and follow, the standing foot: it never reports the swing foot's -1.8 m/s.
TEST(FootGait, LocksOnTheStanceFootNotTheSwingFootThatIsLowerAtFirst) {
  constexpr double kCart = 1.2, kSwing = 3.0, kRise = 0.3;  // m/s, m/s, m/s (the swing foot's lift rate)
  FootReferenced fr{FootConfig{}};
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.01 * k;
    fr.update(twoFeet(t, kCart * t, 1.0, 0.005, 0.3 + kSwing * t, -0.005 + kRise * t));
    if (fr.filterStarted()) {
      EXPECT_NEAR(fr.filteredPose().forward_speed_mps, kCart, 0.05) << "frame " << k;
    }
  }
  EXPECT_TRUE(fr.filterStarted());
  EXPECT_NEAR(fr.filteredPose().distance_m, kCart * 0.40, 0.02);
}

// Running: a stance of 35 % of the stride, flight phases of about 0.11 s with no foot on the ground. In flight nothing
// is measured and the filter holds the speed (a method that read flight as a standstill would fall towards 0).
TEST(FootGait, HoldsTheSpeedInFlight) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const SimRun r = runSim("running_40m", seed);
    double sum = 0, worst = 0;
    int n = 0;
    for (size_t k = 0; k < r.t_s.size(); ++k) {
      if (r.true_stance[k] != 0 || r.true_mps[k] < 3.0) continue;  // flight at running speed
      const double e = std::abs(r.filt_mps[k] - r.true_mps[k]);
      sum += e, worst = std::max(worst, e), ++n;
    }
    ASSERT_GT(n, 200) << "seed " << seed << ": the running gait has flight phases";
    // The speed ripple of the simulated push (3 % at the step frequency, 0.11 m/s) is not measured in flight.
    EXPECT_LT(sum / n, 0.25) << "seed " << seed << " (m/s, mean |error| in flight)";
    EXPECT_LT(worst, 1.0) << "seed " << seed << " (m/s, largest error in flight)";
    // The distance run, filtered and smoothed, within 3 %.
    EXPECT_NEAR(r.filt_m.back() / r.true_m.back(), 1.0, 0.03) << "seed " << seed;
    ASSERT_EQ(r.smooth_m.size(), r.t_s.size());
    EXPECT_NEAR(r.smooth_m.back() / r.true_m.back(), 1.0, 0.03) << "seed " << seed;
  }
}

// The smoother uses the measurements after each instant as well as before: it has no lag, where the live filter
// follows the speed late.
TEST(FootSmoother, HasNoLagOnTheSimulatedWalkAndRun) {
  for (const char* scenario : {"straight_20m", "running_40m"}) {
    const SimRun r = runSim(scenario, 1001);
    ASSERT_EQ(r.smooth_mps.size(), r.t_s.size());
    const double dt = r.t_s[1] - r.t_s[0];
    const double smooth_lag = lagS(r.smooth_mps, r.true_mps, dt), filt_lag = lagS(r.filt_mps, r.true_mps, dt);
    EXPECT_LE(std::abs(smooth_lag), dt + 1e-9) << scenario;
    EXPECT_GT(filt_lag, smooth_lag) << scenario;
    // Its speed is closer to the truth (20 walks: RMS 0.097 against 0.127 m/s; the distance's error is a drift the
    // smoother cannot remove: the last smoothed pose is the filter's).
    double filt_sq = 0, smooth_sq = 0;
    for (size_t k = 0; k < r.t_s.size(); ++k) {
      filt_sq += std::pow(r.filt_mps[k] - r.true_mps[k], 2);
      smooth_sq += std::pow(r.smooth_mps[k] - r.true_mps[k], 2);
    }
    EXPECT_LT(smooth_sq, 0.8 * filt_sq) << scenario;
    EXPECT_DOUBLE_EQ(r.smooth_m.back(), r.filt_m.back()) << scenario;
  }
}

// The running scenarios are opt-in: the walking defaults are unchanged, and running_<L>m has flight phases.
TEST(FootGait, RunningScenariosAreNamedAndWalkingIsUnchanged) {
  const sim::ScenarioConfig walk = sim::namedScenario("straight_20m"), run = sim::namedScenario("running_40m");
  EXPECT_EQ(walk.gait.swing_steps, sim::GaitConfig{}.swing_steps);
  EXPECT_GT(run.gait.swing_steps, 1.0);  // a stance shorter than half the stride
  EXPECT_DOUBLE_EQ(run.straight_length_m, 40.0);
  EXPECT_GT(run.motion.cruise_speed_mps, 3.0);
  EXPECT_THROW(sim::namedScenario("running_m"), std::invalid_argument);
  EXPECT_THROW(sim::namedScenario("running_xm"), std::invalid_argument);
}

// A foot that rolls is not planted even when it is the lowest: here the stance foot pitches down about its heel
// (a foot slap after heel strike: the heel marker, 3.5 cm above the contact, moves while the toe comes down). Its
// markers' speeds spread, so the filter leaves it out and holds the speed, where raw Eq. 1-2 follows the heel marker.
TEST(FootGait, ARollingFootIsNotAMeasurement) {
  constexpr double kCart = 1.0, kSlapStart = 0.5, kSlapEnd = 0.65, kPitch0 = 0.35;  // m/s, s, s, rad
  FootConfig c;
  c.settle_s = 0.0;  // the landing transient check is off: this test is about the rolling check alone
  FootReferenced fr(c);
  const double offs[] = {-0.06, 0.06, 0.16}, zs[] = {0.035, 0.07, 0.025};
  double raw_min = 1e9, filt_min = 1e9, filt_max = -1e9;
  for (int k = 0; k <= 80; ++k) {
    const double t = 0.01 * k, cart_x = kCart * t;
    // Left foot pitch: flat before the slap and after it; during it, from kPitch0 down to 0 about the heel contact
    // (world x 1.0 - 0.06, on the floor).
    const double u = std::clamp((t - kSlapStart) / (kSlapEnd - kSlapStart), 0.0, 1.0);
    const double pitch = t < kSlapStart ? 0.0 : kPitch0 * (1.0 - u);
    MocapFrame f = twoFeet(t, cart_x, 1.0, 0.0, 0.0 + 3.0 * t, 0.10);  // the right foot in swing, high
    for (Marker& m : f.markers) {
      for (int i = 0; i < 3; ++i) {
        const std::string names[] = {"L_HEEL", "L_INSTEP", "L_TOE"};
        if (m.label != names[i]) continue;
        const double dx = offs[i] + 0.06, z = zs[i];  // from the heel contact point
        m.p_m.x() = 1.0 - 0.06 + dx * std::cos(pitch) - z * std::sin(pitch) - cart_x;
        m.p_m.z() = dx * std::sin(pitch) + z * std::cos(pitch);
      }
    }
    const FootStep step = fr.update(f);
    if (t > kSlapStart + 0.01 && t <= kSlapEnd) {
      EXPECT_FALSE(step.planted) << "t " << t;
      raw_min = std::min(raw_min, step.raw_speed_mps);
      filt_min = std::min(filt_min, fr.filteredPose().forward_speed_mps);
      filt_max = std::max(filt_max, fr.filteredPose().forward_speed_mps);
    }
  }
  EXPECT_LT(raw_min, kCart - 0.05);  // the heel marker of the slapping foot is not still (0.08 m/s here)
  EXPECT_NEAR(filt_min, kCart, 0.005);
  EXPECT_NEAR(filt_max, kCart, 0.005);
  EXPECT_GT(fr.counters().not_planted, 0);
}

namespace {

// Synthetic treadmill running (a real runner's kind of foot, docs/foot.md): each foot stands 0.20 s of a 0.64 s
// stride, with flight phases of 0.12 s between stances. A landing foot first slides forward (0.6 m/s for 0.03 s: the
// impact transient, all markers alike), then stays planted while it turns about its toe marker at kTurnRadps (heel
// rise, the forefoot loaded): its markers' velocities spread by up to 0.35 m/s, twice the walking limit
// roll_max_spread_mps, while the toe marker, the contact, stands still. In swing the foot is 10 cm up.
constexpr double kRunMps = 3.8, kStrideS = 0.64, kStanceS = 0.20, kSlideS = 0.03, kSlideMps = 0.6, kTurnRadps = 1.6;

struct RunningFoot {
  double toe_x_m = 0, lift_m = 0, pitch_rad = 0;  // toe marker in the world, lift of the foot, heel-up pitch
  bool sliding = false;                           // in the landing slide
};

RunningFoot runningFoot(double t, double offset_s) {
  const double k = std::floor((t - offset_s) / kStrideS), since = t - offset_s - k * kStrideS;
  const auto landing_x = [](double t_land) { return kRunMps * t_land + 0.5; };
  const double t_land = offset_s + k * kStrideS;
  const double stance_end_x = landing_x(t_land) + kSlideMps * kSlideS;
  RunningFoot f;
  if (since < kStanceS) {
    f.toe_x_m = landing_x(t_land) + kSlideMps * std::min(since, kSlideS);
    f.pitch_rad = kTurnRadps * since;
    f.sliding = since < kSlideS;
  } else {
    const double u = (since - kStanceS) / (kStrideS - kStanceS);
    f.toe_x_m = stance_end_x + u * (landing_x(t_land + kStrideS) - stance_end_x);
    f.lift_m = 0.10;
  }
  return f;
}

MocapFrame runningFrame(double t) {
  MocapFrame f;
  f.time_us = static_cast<int64_t>(std::llround(t * 1e6));
  const char* names[2][3] = {{"L_HEEL", "L_INSTEP", "L_TOE"}, {"R_HEEL", "R_INSTEP", "R_TOE"}};
  const double offs[] = {-0.22, -0.10, 0.0}, zs[] = {0.035, 0.07, 0.025};  // from the toe marker; heights
  for (int side = 0; side < 2; ++side) {
    const RunningFoot foot = runningFoot(t, side == 0 ? 0.5 * kStrideS : 0.0);
    for (int i = 0; i < 3; ++i) {
      // Turned about the toe marker in the x-z plane, the heel going up.
      const double dx = offs[i], dz = zs[i] - zs[2], c = std::cos(foot.pitch_rad), s = std::sin(foot.pitch_rad);
      Marker m;
      m.label = names[side][i];
      m.visible = true;
      m.p_m = {foot.toe_x_m + dx * c + dz * s - kRunMps * t, side == 0 ? 0.1 : -0.1,
               zs[2] + foot.lift_m + dz * c - dx * s};
      f.markers.push_back(m);
    }
  }
  return f;
}

}  // namespace

// Running on real feet: no standstill, flight phases, short stances whose feet turn faster than a walker's. The
// filter starts in the first strides and measures the belt from the planted feet only; with the walking limits (a
// fixed spread of 0.15 m/s, half the previous stance to settle) it never started on the real running recording.
TEST(FootGait, StartsAndTracksOnRunningFeetThatTurnInStance) {
  FootReferenced fr{FootConfig{}};
  double started_s = -1, worst = 0;
  int planted = 0;
  for (int k = 0; k <= 400; ++k) {
    const double t = 0.01 * k;
    const FootStep step = fr.update(runningFrame(t));
    for (double offset : {0.0, 0.5 * kStrideS}) {
      const RunningFoot foot = runningFoot(t, offset);
      // The landing slide is early stance: never a measurement.
      if (step.planted && foot.sliding && foot.lift_m == 0 && step.stance == (offset == 0 ? Foot::kRight : Foot::kLeft))
        ADD_FAILURE() << "t " << t << ": the sliding landing foot was measured";
    }
    planted += step.planted;
    if (fr.filterStarted() && started_s < 0) started_s = t;
    if (started_s >= 0) worst = std::max(worst, std::abs(fr.filteredPose().forward_speed_mps - kRunMps));
  }
  ASSERT_GE(started_s, 0.0) << "the filter never started";
  // The recording starts in the right foot's stance, taken as settled: the filter starts on its first flat frames.
  // The next stance of each foot has no previous stance to scale its settling by (settle_s, 0.30 s, is longer than a
  // running stance) and is left out; every later one is measured after 30 % of it.
  EXPECT_LT(started_s, kStanceS);
  // Of 400 frames: about 2 x 5 stances x 70 % of 0.20 s at 100 Hz.
  EXPECT_GT(planted, 150);
  EXPECT_LT(worst, 0.01 * kRunMps);  // the planted toe stands still: only the slide could bias it
  EXPECT_NEAR(fr.filteredPose().distance_m, kRunMps * 4.0, 0.01 * kRunMps * 4.0);

  // The walking limits alone: the turning feet are never flat enough, the filter never starts.
  FootConfig walking;
  walking.roll_max_spread_speed_fraction = 0.0;
  walking.flight_settle_stance_fraction = walking.settle_stance_fraction;
  FootReferenced old(walking);
  for (int k = 0; k <= 400; ++k) old.update(runningFrame(0.01 * k));
  EXPECT_FALSE(old.filterStarted());
}
