// Gait events (the foot velocity algorithm) and stride metrics (analysis/gait.hpp) against the simulation's own truth:
// its footfalls (placements, contact and lift-off instants) from sim::Scenario::footfalls(), not from a detector.
#include "mocart/analysis/gait.hpp"
#include "mocart/core/estimator.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/core/smoothed_markers.hpp"
#include "mocart/sim/scenario.hpp"
#include "test_sim_inputs.hpp"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

using namespace mocart;
using namespace mocart::gait;

namespace {

const FootLabels kSimFeet{{"L_HEEL", "L_INSTEP", "L_TOE"}, {"R_HEEL", "R_INSTEP", "R_TOE"}};

/// Exact world markers of a simulated session (its ground truth) as gait frames.
std::vector<GaitFrame> truthFrames(const sim::Scenario& sc) {
  std::vector<GaitFrame> out;
  for (const sim::TruthSample& s : sc.truth()) out.push_back({s.time_us, s.markers});
  return out;
}

/// The simulation's true footfalls as gait footfalls (planted heel positions, contact and lift-off instants).
std::vector<Footfall> trueFootfalls(const sim::Scenario& sc) {
  std::vector<Footfall> out;
  for (const sim::TrueFootfall& t : sc.footfalls()) {
    Footfall f;
    f.foot = t.side == 1 ? Foot::kLeft : Foot::kRight;
    f.strike_us = sc.start_us() + static_cast<int64_t>(std::llround(t.contact_s * 1e6));
    f.off_us = t.lift_s < 0 ? -1 : sc.start_us() + static_cast<int64_t>(std::llround(t.lift_s * 1e6));
    f.heel_m = t.heel_m;
    out.push_back(f);
  }
  return out;
}

struct Timing {
  int truths = 0, matched = 0;
  double mean_abs_s = 0, max_abs_s = 0, mean_s = 0;
};

/// Each true instant matched with the nearest detected event of that foot and kind within window_s.
Timing score(const std::vector<GaitEvent>& ev, const std::vector<Footfall>& truth, EventKind kind,
             double window_s = 0.1) {
  Timing t;
  for (const Footfall& f : truth) {
    const int64_t us = kind == EventKind::kFootStrike ? f.strike_us : f.off_us;
    if (us < 0) continue;
    ++t.truths;
    double best = 1e9;
    for (const GaitEvent& e : ev) {
      const double d = static_cast<double>(e.time_us - us) * 1e-6;
      if (e.foot == f.foot && e.kind == kind && std::abs(d) < std::abs(best)) best = d;
    }
    if (std::abs(best) > window_s) continue;
    ++t.matched;
    t.mean_abs_s += std::abs(best);
    t.mean_s += best;
    t.max_abs_s = std::max(t.max_abs_s, std::abs(best));
  }
  if (t.matched > 0) t.mean_abs_s /= t.matched, t.mean_s /= t.matched;
  return t;
}

}  // namespace

TEST(GaitStats, MeanSdAndCoefficientOfVariation) {
  const Stat s = statOf({1.0, 2.0, 3.0, kNaN, 4.0});
  EXPECT_EQ(s.n, 4);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_NEAR(s.sd, std::sqrt(5.0 / 3.0), 1e-12);  // n - 1
  EXPECT_NEAR(s.cv_pct, 100.0 * std::sqrt(5.0 / 3.0) / 2.5, 1e-9);
  EXPECT_EQ(statOf({}).n, 0);
  EXPECT_TRUE(std::isnan(statOf({1.0}).sd));
}

TEST(GaitStrides, DefinitionsOnATurningPath) {
  // Footprints along a line turned 30 degrees: left on the left (+w/2), right on the right, steps of L.
  const double L = 0.7, W = 0.2, yaw = 0.5236;
  const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw)), n(-std::sin(yaw), std::cos(yaw));
  std::vector<Footfall> falls;
  for (int k = 0; k < 6; ++k) {
    Footfall f;
    f.foot = k % 2 == 0 ? Foot::kLeft : Foot::kRight;
    f.strike_us = k * 500000;         // step time 0.5 s
    f.off_us = f.strike_us + 600000;  // stance 0.6 s
    f.heel_m = k * L * u + (k % 2 == 0 ? 0.5 : -0.5) * W * n;
    falls.push_back(f);
  }
  StrideCounters c;
  const std::vector<Stride> s = strides(falls, {}, &c);
  ASSERT_EQ(s.size(), 4u);  // footfalls 2..5 close a stride each
  EXPECT_EQ(c.strides, 4);
  for (const Stride& x : s) {
    EXPECT_NEAR(x.step_length_m, L, 1e-9);
    EXPECT_NEAR(x.stride_length_m, 2 * L, 1e-9);
    EXPECT_NEAR(x.step_width_m, W, 1e-9);
    EXPECT_NEAR(x.stride_time_s, 1.0, 1e-9);
    EXPECT_NEAR(x.step_time_s, 0.5, 1e-9);
    EXPECT_NEAR(x.cadence_spm, 120.0, 1e-9);
    EXPECT_NEAR(x.speed_mps, 1.4, 1e-9);
    EXPECT_NEAR(x.stance_s, 0.6, 1e-9);
    EXPECT_NEAR(x.swing_s, 0.4, 1e-9);
  }
  // Distance walked at each stride's start: the footfalls before it, one step length each (the first: a diagonal).
  const double first = std::hypot(L, W);
  EXPECT_NEAR(s[0].distance_m, 0.0, 1e-9);
  EXPECT_NEAR(s[1].distance_m, first, 1e-9);
  EXPECT_NEAR(s[2].distance_m, first + L, 1e-9);
  // A missing footfall (L0 R1 L2 - L4 R5) breaks the alternation: no stride across it (L2-L4, R1-R5), counted.
  falls.erase(falls.begin() + 3);
  const std::vector<Stride> s2 = strides(falls, {}, &c);
  EXPECT_EQ(c.not_alternating, 2);
  EXPECT_EQ(s2.size(), 1u);
}

TEST(GaitEvents, ExactSimMarkersMatchTheTrueContactsAndLiftOffs) {
  const sim::Scenario sc(sim::namedScenario("rectangle_cw"), 1001, 0);
  const std::vector<GaitFrame> frames = truthFrames(sc);
  const std::vector<GaitEvent> ev = detectEvents(frames, kSimFeet);
  const std::vector<Footfall> truth = trueFootfalls(sc);
  const Timing fs = score(ev, truth, EventKind::kFootStrike);
  const Timing fo = score(ev, truth, EventKind::kFootOff);
  // The model's foot has a velocity step at contact and lift-off (its swing height is a half sine): the smoothed
  // velocity's extremum is half a velocity span (25 ms) before the contact and after the lift-off. Real feet slow
  // down before contact (the C3D walks: 3-9 ms, test_tools_real_foot.cpp).
  constexpr double kMeanTolS = 0.030, kMaxTolS = 0.050;
  EXPECT_EQ(fs.matched, fs.truths);
  EXPECT_GE(fo.matched, fo.truths - 1);  // the last lift-off may fall after the end of the walk
  EXPECT_LT(fs.mean_abs_s, kMeanTolS) << "foot strike mean error " << fs.mean_s;
  EXPECT_LT(fs.max_abs_s, kMaxTolS);
  EXPECT_LT(fo.mean_abs_s, kMeanTolS) << "foot off mean error " << fo.mean_s;
  EXPECT_LT(fo.max_abs_s, kMaxTolS);
  // No extra events: one strike per true footfall.
  const auto strikes =
      std::count_if(ev.begin(), ev.end(), [](const GaitEvent& e) { return e.kind == EventKind::kFootStrike; });
  EXPECT_EQ(strikes, fs.truths);
  std::printf(
      "[gait] rectangle_cw exact markers: %d footfalls; foot strike mean |err| %.1f ms (bias %.1f) max %.1f; "
      "foot off mean |err| %.1f ms (bias %.1f) max %.1f\n",
      fs.truths, fs.mean_abs_s * 1e3, fs.mean_s * 1e3, fs.max_abs_s * 1e3, fo.mean_abs_s * 1e3, fo.mean_s * 1e3,
      fo.max_abs_s * 1e3);
}

TEST(GaitEvents, DoNotDependOnTheWalkingDirection) {
  const sim::Scenario sc(sim::namedScenario("straight_20m"), 3, 0);
  std::vector<GaitFrame> frames = truthFrames(sc);
  const std::vector<GaitEvent> ev = detectEvents(frames, kSimFeet);
  for (double yaw : {0.7, 2.0, -2.9}) {
    std::vector<GaitFrame> turned = frames;
    for (GaitFrame& f : turned) {
      for (Marker& m : f.markers) m.p_m = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * m.p_m;
    }
    const std::vector<GaitEvent> ev2 = detectEvents(turned, kSimFeet);
    ASSERT_EQ(ev2.size(), ev.size()) << "yaw " << yaw;
    for (size_t i = 0; i < ev.size(); ++i) {
      EXPECT_EQ(ev2[i].time_us, ev[i].time_us);
      EXPECT_EQ(ev2[i].foot, ev[i].foot);
      EXPECT_EQ(ev2[i].kind, ev[i].kind);
    }
  }
  EXPECT_GT(ev.size(), 40u);  // 20 m in 0.7 m steps, two events per step
}

TEST(GaitMetrics, SimWalkStepLengthAndCadenceMatchTheTruthWithinOnePercent) {
  const sim::Scenario sc(sim::namedScenario("rectangle_cw"), 1001, 0);
  const std::vector<GaitFrame> frames = truthFrames(sc);
  const std::vector<Stride> det = strides(footfalls(detectEvents(frames, kSimFeet), frames, kSimFeet));
  const std::vector<Stride> tru = strides(trueFootfalls(sc));
  ASSERT_GT(tru.size(), 100u);     // a 112 m loop in 1.4 m strides, both feet
  constexpr double kTolPct = 1.0;  // the "mean within 1 %"
  for (const MetricInfo& m : metrics()) {
    const SideStats d = statsOf(det, m.member), t = statsOf(tru, m.member);
    const double diff = 100.0 * (d.both.mean - t.both.mean) / t.both.mean;
    std::printf("[gait] %-14s detected %.4f (n %d, cv %.1f %%)  truth %.4f (n %d)  diff %+.2f %%\n", m.name,
                d.both.mean, d.both.n, d.both.cv_pct, t.both.mean, t.both.n, diff);
    const std::string key = m.key;
    if (key == "step_length_m" || key == "stride_length_m" || key == "cadence_spm" || key == "stride_time_s" ||
        key == "step_time_s" || key == "speed_mps") {
      EXPECT_LT(std::abs(diff), kTolPct) << m.name;
    }
  }
  // The model's own figures: 0.70 m steps, so the truth's mean is that (corners shorten the inner foot's steps).
  EXPECT_NEAR(statsOf(tru, &Stride::step_length_m).both.mean, 0.70, 0.01);
  EXPECT_NEAR(statsOf(tru, &Stride::step_width_m).both.mean, 0.18, 0.01);
}

namespace {

/// The session through the estimator in-process: the live world markers (MARKERS_WORLD) and the markers placed with
/// the whole-session fused smoothed track (MARKERS_WORLD_SMOOTHED, as mocart-offline writes them).
struct Estimated {
  std::vector<GaitFrame> live, smoothed;
};

Estimated estimate(const sim::Scenario& sc) {
  EstimatorConfig cfg;
  Estimator est(cfg);
  Estimated out;
  auto take = [&](const EstimatorOutputs& o) {
    for (const WorldMarkers& w : o.markers) out.live.push_back({w.time_us, w.markers});
  };
  for (EstimatorInput& in : test::simInputs(sc)) take(est.push(std::move(in)));
  take(est.flush());
  std::vector<CartPose> track;
  for (const CartPose& p : est.finish().poses) {
    if (p.method == Method::kFusedSmoothed && p.valid) track.push_back(p);
  }
  for (const MocapFrame& f : sc.mocap()) {
    const auto pose = interpolatePose(track, f.time_us);
    if (pose) out.smoothed.push_back({f.time_us, placeMarkers(f, *pose, cfg.limits.max_marker_range_m).markers});
  }
  return out;
}

}  // namespace

// The whole chain: the simulated mocap (noise, vibration, dropouts, whole-foot occlusions) placed in the world with
// the estimated poses. Live and smoothed, the 112 m loop's mean step length, stride length and cadence are within
// the 1 % of the simulation's truth; the events within a few frames.
TEST(GaitMetrics, EstimatedWorldMarkersOfASimWalkMatchTheTruth) {
  const sim::Scenario sc(sim::namedScenario("rectangle_cw"), 1001, 0);
  const Estimated e = estimate(sc);
  ASSERT_GT(e.smoothed.size(), 5000u);
  const std::vector<Footfall> truth_falls = trueFootfalls(sc);
  const std::vector<Stride> tru = strides(truth_falls);
  constexpr double kTolPct = 1.0;  // the "mean within 1 %"
  // The noisy markers' events: the model's flat late-swing vertical velocity (a half-sine lift) lets the 2.3 mm cart
  // vibration move the extremum along it; measured 45-50 ms on average, some strikes lost to occlusions.
  constexpr double kEventMeanTolS = 0.060;
  constexpr double kMatchedFraction = 0.85;
  for (const auto* frames : {&e.live, &e.smoothed}) {
    const char* which = frames == &e.live ? "live" : "smoothed";
    const std::vector<GaitEvent> ev = detectEvents(*frames, kSimFeet);
    const Timing fs = score(ev, truth_falls, EventKind::kFootStrike), fo = score(ev, truth_falls, EventKind::kFootOff);
    StrideCounters c;
    const std::vector<Stride> det = strides(footfalls(ev, *frames, kSimFeet), {}, &c);
    std::printf(
        "[gait] %s markers: %d of %d foot strikes (mean |err| %.1f ms, max %.1f), %d of %d foot offs (%.1f, "
        "%.1f); %lld strides (%lld not alternating, %lld too long)\n",
        which, fs.matched, fs.truths, fs.mean_abs_s * 1e3, fs.max_abs_s * 1e3, fo.matched, fo.truths,
        fo.mean_abs_s * 1e3, fo.max_abs_s * 1e3, static_cast<long long>(c.strides),
        static_cast<long long>(c.not_alternating), static_cast<long long>(c.too_long));
    EXPECT_GE(fs.matched, kMatchedFraction * fs.truths) << which;
    EXPECT_GE(fo.matched, kMatchedFraction * fo.truths) << which;
    EXPECT_LT(fs.mean_abs_s, kEventMeanTolS) << which;
    EXPECT_LT(fo.mean_abs_s, kEventMeanTolS) << which;
    EXPECT_GT(det.size(), tru.size() * 9 / 10) << which;
    for (double Stride::*m : {&Stride::step_length_m, &Stride::stride_length_m, &Stride::cadence_spm}) {
      const double d = statsOf(det, m).both.mean, t = statsOf(tru, m).both.mean;
      std::printf("[gait]   %s: detected %.4f truth %.4f diff %+.2f %%\n", which, d, t, 100 * (d - t) / t);
      EXPECT_LT(std::abs(100 * (d - t) / t), kTolPct) << which;
    }
  }
}

// Missed events (an occluded swing): a footfall whose foot off and next foot strike were both missed keeps its
// footprint where the foot stood (its window ends when the foot swings again), and no stride crosses the gap.
TEST(GaitStrides, AFootfallWithItsNextEventsMissedKeepsItsFootprint) {
  const sim::Scenario sc(sim::namedScenario("straight_20m"), 3, 0);
  const std::vector<GaitFrame> frames = truthFrames(sc);
  std::vector<GaitEvent> ev = detectEvents(frames, kSimFeet);
  // The 10th left foot strike's following left foot off and left foot strike are dropped.
  int left_strikes = 0;
  size_t at = 0;
  for (size_t i = 0; i < ev.size(); ++i) {
    if (ev[i].foot == Foot::kLeft && ev[i].kind == EventKind::kFootStrike && ++left_strikes == 10) at = i;
  }
  ASSERT_GT(at, 0u);
  int dropped = 0;
  for (size_t i = at + 1; i < ev.size() && dropped < 2;) {
    if (ev[i].foot == Foot::kLeft) {
      ev.erase(ev.begin() + static_cast<std::ptrdiff_t>(i));
      ++dropped;
    } else {
      ++i;
    }
  }
  const std::vector<Footfall> falls = footfalls(ev, frames, kSimFeet);
  const auto it =
      std::find_if(falls.begin(), falls.end(), [&](const Footfall& f) { return f.strike_us == ev[at].time_us; });
  ASSERT_NE(it, falls.end());
  EXPECT_EQ(it->off_us, -1);  // no foot off before the foot's next event
  // The model's footprint there: the true footfall nearest in time.
  const std::vector<Footfall> truth = trueFootfalls(sc);
  const auto near = std::min_element(truth.begin(), truth.end(), [&](const Footfall& a, const Footfall& b) {
    const auto d = [&](const Footfall& f) {
      return f.foot == Foot::kLeft ? std::abs(static_cast<double>(f.strike_us - it->strike_us)) : 1e300;
    };
    return d(a) < d(b);
  });
  constexpr double kFootprintM = 0.02;  // the slip (2.5 cm) is mostly over before the foot plants
  EXPECT_LT((near->heel_m - it->heel_m).norm(), kFootprintM);
  StrideCounters c;
  const std::vector<Stride> s = strides(falls, {}, &c);
  EXPECT_GE(c.not_alternating, 1);
  for (const Stride& x : s) EXPECT_NEAR(x.stride_length_m, 1.4, 0.05) << x.start_us;  // 0.7 m steps, straight
}
