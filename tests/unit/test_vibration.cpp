// The cameras' common-mode shake estimated from stationary reference markers and removed (core/vibration.hpp,
// docs/vibration_removal.md): synthetic frames whose every marker is shaken by one known vector.
#include "mocart/core/estimator.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/core/vibration.hpp"
#include "mocart/sim/scenario.hpp"

#include "test_sim_inputs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>

using namespace mocart;

namespace {

constexpr double kRateHz = 100.0;
constexpr double kSpeed = 1.25;            // m/s, the paper's walking speed
constexpr double kShakeSd = 2.27e-3;       // m, the paper's moving-cart s.d.
constexpr double kShakeCorrS = 0.02;       // s, the simulation's vibration correlation time
constexpr double kMarkerNoise = 0.024e-3;  // m, the paper's still-cart s.d.

struct Synthetic {
  std::vector<MocapFrame> frames;
  std::vector<CartPose> true_poses;
  std::vector<Eigen::Vector3d> shake;  // the common shake of each frame, cart frame
};

/// A cart driving straight along world x at kSpeed past stationary markers: references REF_A/REF_B at x = 6 m
/// (in view from 5.6 m before them, as the cameras' box reaches 0.4..5 m), a non-reference stationary STILL beside
/// them, and two markers riding on the cart (FOOT_L, FOOT_R). Every visible marker gets the same AR(1) shake.
Synthetic makeFrames(double seconds, uint32_t seed, bool shake_on = true) {
  Synthetic s;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double dt = 1.0 / kRateHz, a = std::exp(-dt / kShakeCorrS);
  Eigen::Vector3d vib(n01(rng), n01(rng), n01(rng));
  const std::vector<std::pair<std::string, Eigen::Vector3d>> fixed = {
      {"REF_A", {6.0, 0.5, 0.3}}, {"REF_B", {6.0, -0.5, 0.3}}, {"STILL", {6.0, 0.0, 0.3}}};
  const std::vector<std::pair<std::string, Eigen::Vector3d>> riding = {{"FOOT_L", {1.0, 0.15, 0.1}},
                                                                       {"FOOT_R", {1.1, -0.15, 0.1}}};
  const MocapView view;
  for (int k = 0; k * dt <= seconds; ++k) {
    const double t = k * dt;
    for (int i = 0; i < 3; ++i) vib(i) = a * vib(i) + std::sqrt(1 - a * a) * n01(rng);
    const Eigen::Vector3d shake = shake_on ? Eigen::Vector3d(kShakeSd * vib) : Eigen::Vector3d::Zero();
    CartPose p;
    p.time_us = static_cast<int64_t>(std::llround(t * 1e6));
    p.method = Method::kFused;
    p.x_m = kSpeed * t;
    p.forward_speed_mps = kSpeed;
    p.valid = true;
    MocapFrame f;
    f.time_us = p.time_us;
    f.seq = k;
    f.frame_number = k + 1;
    int32_t id = 0;
    auto add = [&](const std::string& label, const Eigen::Vector3d& cart, bool visible) {
      Marker m;
      m.label = label;
      m.id = id++;
      m.visible = visible;
      if (visible) m.p_m = cart + shake + kMarkerNoise * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      f.markers.push_back(m);
    };
    for (const auto& [l, w] : riding) add(l, w, true);
    for (const auto& [l, w] : fixed) {
      const Eigen::Vector3d c = worldToCart(p.x_m, p.y_m, p.yaw_rad, w);
      add(l, c, view.contains(c));
    }
    s.frames.push_back(std::move(f));
    s.true_poses.push_back(p);
    s.shake.push_back(shake);
  }
  return s;
}

VibrationConfig refsConfig() {
  VibrationConfig v;
  v.stationary_labels = {"REF_A", "REF_B"};
  return v;
}

/// Sample standard deviation.
double sd(const std::vector<double>& x) {
  if (x.size() < 2) return kNaN;
  double m = 0;
  for (double v : x) m += v;
  m /= static_cast<double>(x.size());
  double s = 0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

/// The check's high-pass (as the paper's "high-pass filtered", docs/vibration_removal.md): 2nd-order Butterworth at
/// 1 Hz, forward and backward (zero phase); a second at each end left out.
std::vector<double> highpass(const std::vector<double>& x) {
  constexpr double kCutHz = 1.0;
  const double k = std::tan(kPi * kCutHz / kRateHz), norm = 1.0 / (1.0 + std::sqrt(2.0) * k + k * k);
  const double b0 = norm, b1 = -2.0 * norm, b2 = norm;
  const double a1 = 2.0 * (k * k - 1.0) * norm, a2 = (1.0 - std::sqrt(2.0) * k + k * k) * norm;
  auto pass = [&](std::vector<double> v) {
    double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
    for (double& s : v) {
      const double y = b0 * s + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
      x2 = x1, x1 = s, y2 = y1, y1 = y;
      s = y;
    }
    std::reverse(v.begin(), v.end());
    return v;
  };
  // Its start-up from rest: the series' straight line (least squares) taken out first, so no step starts it.
  const double n = static_cast<double>(x.size());
  double st = 0, sx = 0, stt = 0, stx = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double t = static_cast<double>(i);
    st += t, sx += x[i], stt += t * t, stx += t * x[i];
  }
  const double slope = (n * stx - st * sx) / (n * stt - st * st), icpt = (sx - slope * st) / n;
  std::vector<double> d(x.size());
  for (size_t i = 0; i < x.size(); ++i) d[i] = x[i] - icpt - slope * static_cast<double>(i);
  std::vector<double> y = pass(pass(d));
  const size_t edge = static_cast<size_t>(kRateHz);
  if (y.size() <= 2 * edge) return {};
  return std::vector<double>(y.begin() + static_cast<long>(edge), y.end() - static_cast<long>(edge));
}

}  // namespace

TEST(Vibration, ReferenceLabelsAreResolvedOncePerLayout) {
  VibrationConfig v;
  v.stationary_labels = {"B", "A"};
  FiducialConfig f;
  f.markers = {{"A", Eigen::Vector3d::Zero()}, {"C", Eigen::Vector3d::Zero()}};
  ReferenceMarkers r(v, f);
  EXPECT_EQ(r.size(), 3u);  // A (both lists: once), C, B
  MocapFrame fr;
  for (const char* l : {"X", "C", "A", "A", "B"}) fr.markers.push_back(Marker{l, 0, {}, true, 0});
  const std::vector<int> first = r.resolve(fr);
  EXPECT_EQ(first, (std::vector<int>{-1, 1, 0, -1, 2}));  // a label twice: only its first index is the reference
  const int64_t n = r.resolutions();
  for (int k = 0; k < 10; ++k) r.resolve(fr);
  EXPECT_EQ(r.resolutions(), n) << "the same layout again must not be resolved again";
  fr.markers[0].label = "B";  // a new layout at one index
  fr.markers[4].label = "X";
  EXPECT_EQ(r.resolve(fr), (std::vector<int>{2, 1, 0, -1, -1}));
  EXPECT_EQ(r.resolutions(), n + 2);
  // A frame that names its layout (MocapFrame::layout_id) is taken by it: the same id again is not compared label by
  // label (so a label changed under the same id, which no decoder makes, is not seen), a new id is.
  fr.layout_id = 7;
  EXPECT_EQ(r.resolve(fr), (std::vector<int>{2, 1, 0, -1, -1}));
  fr.markers[1].label = "X";
  EXPECT_EQ(r.resolve(fr), (std::vector<int>{2, 1, 0, -1, -1}));
  fr.layout_id = 8;
  EXPECT_EQ(r.resolve(fr), (std::vector<int>{2, -1, 0, -1, -1}));
  EXPECT_EQ(r.resolutions(), n + 3);
}

TEST(Vibration, ACommonShakeIsRemovedFromEveryMarker) {
  const Synthetic s = makeFrames(6.0, 11);
  VibrationEstimator est(refsConfig());
  // Each marker's cart-frame error after removal, per axis, on the frames with an estimate (contiguous here).
  std::array<std::vector<double>, 3> raw, foot, still;
  int valid = 0, with_refs = 0;
  const Eigen::Vector3d foot_true(1.0, 0.15, 0.1);
  for (size_t k = 0; k < s.frames.size(); ++k) {
    MocapFrame f = s.frames[k];
    const auto e = est.update(f, s.true_poses[k]);
    if (!e) continue;
    ++with_refs;
    if (!e->valid) continue;
    ++valid;
    EXPECT_EQ(e->references, 2);
    removeVibration(f, e->offset_m);
    ASSERT_TRUE(f.markers[4].visible);  // STILL is in view whenever the references are
    const Eigen::Vector3d still_true = worldToCart(s.true_poses[k].x_m, 0, 0, {6.0, 0.0, 0.3});
    for (size_t i = 0; i < 3; ++i) {
      const int a = static_cast<int>(i);
      raw[i].push_back(s.frames[k].markers[0].p_m(a) - foot_true(a));
      foot[i].push_back(f.markers[0].p_m(a) - foot_true(a));
      still[i].push_back(f.markers[4].p_m(a) - still_true(a));
    }
  }
  // The references are in view for (5.0 - 0.4) m / 1.25 m/s = 3.7 s; all but the warm-up have an estimate.
  EXPECT_NEAR(with_refs, 3.7 * kRateHz, 3);
  EXPECT_GE(valid, with_refs - static_cast<int>(est.warmupSeconds() * kRateHz) - 2);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(sd(raw[i]), kShakeSd, 0.35 * kShakeSd) << "the synthetic shake is not what the test meant";
    // What is left on markers that are not references is the estimate's error: its fast part (what the check's
    // 1 Hz high-pass keeps; raw about 2.1 mm) below the goal of 0.5 mm; all of it (the references' fits'
    // slowly varying error included) below half the raw shake.
    EXPECT_LT(sd(highpass(foot[i])), 0.5e-3) << "axis " << i;
    EXPECT_LT(sd(highpass(still[i])), 0.5e-3) << "axis " << i;
    EXPECT_LT(sd(foot[i]), 0.5 * kShakeSd) << "axis " << i;
  }
}

TEST(Vibration, AReferenceDriftingWithThePoseErrorIsNotTakenForShake) {
  // No shake at all; the pose the estimator is given drifts from the truth as uncalibrated odometry does (5 mm/s
  // along the path: a 0.4 % distance scale error at 1.25 m/s; 2 mm/s across it): the references' world positions
  // move steadily. A plain low-pass of time constant highpass_s lags such a drift by highpass_s * drift and would
  // take that for shake (2.7 mm here).
  const Synthetic s = makeFrames(6.0, 12, false);
  const VibrationConfig cfg = refsConfig();
  VibrationEstimator est(cfg);
  const Eigen::Vector2d drift(0.005, 0.002);  // m/s
  const double plain_lag = cfg.highpass_s * drift.norm();
  double worst = 0, worst_settled = 0;
  int valid = 0;
  int64_t first_us = -1;
  for (size_t k = 0; k < s.frames.size(); ++k) {
    CartPose p = s.true_poses[k];
    const double t = static_cast<double>(p.time_us) * 1e-6;
    p.x_m += drift.x() * t;
    p.y_m += drift.y() * t;
    // The frames stay those of the true pose: the markers' world positions move with the pose's error.
    const auto e = est.update(s.frames[k], p);
    if (!e) continue;
    if (first_us < 0) first_us = e->time_us;
    if (!e->valid) continue;
    ++valid;
    worst = std::max(worst, e->offset_m.norm());
    // Settled: in view for four time constants (its fit has the drift's slope).
    if (static_cast<double>(e->time_us - first_us) * 1e-6 > 4 * cfg.highpass_s) {
      worst_settled = std::max(worst_settled, e->offset_m.norm());
    }
  }
  ASSERT_GT(valid, 300);
  EXPECT_LT(worst, 0.5 * plain_lag) << "the drift was taken for shake";
  EXPECT_LT(worst_settled, 0.3 * plain_lag) << "the drift was taken for shake";
}

TEST(Vibration, WithoutAPoseOrAReferenceThereIsNoEstimate) {
  const Synthetic s = makeFrames(1.0, 13);
  VibrationEstimator est(refsConfig());
  MocapFrame none = s.frames[0];
  for (Marker& m : none.markers) m.visible = m.label == "FOOT_L" || m.label == "FOOT_R";
  EXPECT_FALSE(est.update(none, s.true_poses[0]).has_value());
  CartPose unposed_later = s.true_poses[100];  // 1 s in: the references are in view
  unposed_later.valid = false;
  const MocapFrame& f = s.frames[100];
  ASSERT_TRUE(f.markers[2].visible);
  const auto e = est.update(f, unposed_later);
  ASSERT_TRUE(e.has_value());
  EXPECT_FALSE(e->valid);
  EXPECT_EQ(e->offset_m, Eigen::Vector3d::Zero());
  EXPECT_FALSE(VibrationEstimator(VibrationConfig{}).configured());
}

TEST(Vibration, TheTwoSidedEstimateBeatsTheCausalOne) {
  const Synthetic s = makeFrames(6.0, 14);
  const VibrationConfig cfg = refsConfig();
  VibrationEstimator live(cfg);
  ReferenceMarkers refs(cfg, {});
  std::vector<VibrationFrame> frames;
  std::vector<size_t> at;
  double live_sq = 0;
  int live_n = 0;
  for (size_t k = 0; k < s.frames.size(); ++k) {
    const auto e = live.update(s.frames[k], s.true_poses[k]);
    VibrationFrame v = sightReferences(s.frames[k], s.true_poses[k], refs);
    if (!v.sightings.empty()) frames.push_back(std::move(v)), at.push_back(k);
    if (e && e->valid) live_sq += (e->offset_m - s.shake[k]).squaredNorm(), ++live_n;
  }
  const std::vector<VibrationEstimate> off = estimateVibrationTwoSided(frames, cfg, refs.size());
  ASSERT_EQ(off.size(), frames.size());
  double off_sq = 0;
  int off_n = 0;
  for (size_t j = 0; j < off.size(); ++j) {
    EXPECT_EQ(off[j].time_us, s.frames[at[j]].time_us);
    if (!off[j].valid) continue;
    off_sq += (off[j].offset_m - s.shake[at[j]]).squaredNorm(), ++off_n;
  }
  // Every frame with a reference in view has a two-sided estimate (no warm-up: the fit has the frames after it).
  EXPECT_EQ(off_n, static_cast<int>(frames.size()));
  ASSERT_GT(live_n, 300);
  const double live_rms = std::sqrt(live_sq / live_n), off_rms = std::sqrt(off_sq / off_n);
  EXPECT_LT(off_rms, 0.8 * live_rms) << "live " << live_rms << " m, two-sided " << off_rms << " m";
  EXPECT_LT(off_rms, 0.3 * kShakeSd);
}

// ---- Through the whole estimator, on a simulated session (its own markers, encoders and gyro).

namespace {

/// The simulated straight walk with stationary markers added to its mocap frames: references REF_k every 4 m
/// along the path (1.2 m to the left, on the floor) and STILL_k beside each (not a reference). Each is where the
/// true pose puts it plus the frame's common shake (taken from a subject marker's error against its true position),
/// when the cameras' box sees it. refs = false: no stationary marker is ever in view (their labels are present).
std::vector<EstimatorInput> withStationaryMarkers(const sim::Scenario& sc, bool refs_in_view) {
  const std::vector<sim::TruthSample> all_truth = sc.truth();
  std::map<int64_t, const sim::TruthSample*> truth;
  for (const auto& t : all_truth) truth[t.time_us] = &t;
  std::vector<EstimatorInput> in = test::simInputs(sc);
  const MocapView view;
  for (EstimatorInput& x : in) {
    auto* f = std::get_if<MocapFrame>(&x);
    if (!f) continue;
    const auto it = truth.find(f->time_us);
    const sim::TruthSample* ts = it == truth.end() ? nullptr : it->second;
    Eigen::Vector3d shake = Eigen::Vector3d::Constant(kNaN);
    for (size_t i = 0; ts && i < f->markers.size() && i < ts->markers.size(); ++i) {
      if (!f->markers[i].visible) continue;
      shake = f->markers[i].p_m - worldToCart(ts->x_m, ts->y_m, ts->yaw_rad, ts->markers[i].p_m);
      break;
    }
    for (int k = 1; k <= 5; ++k) {
      for (const char* kind : {"REF_", "STILL_"}) {
        Marker m;
        m.label = kind + std::to_string(k);
        m.id = static_cast<int32_t>(f->markers.size());
        const Eigen::Vector3d w(4.0 * k + (kind[0] == 'S' ? 0.3 : 0.0), 1.2, 0.0);
        if (ts && shake.allFinite() && refs_in_view) {
          const Eigen::Vector3d c = worldToCart(ts->x_m, ts->y_m, ts->yaw_rad, w);
          if (view.contains(c)) m.visible = true, m.p_m = c + shake;
        }
        f->markers.push_back(m);
      }
    }
  }
  return in;
}

struct Outputs {
  std::vector<CartPose> poses;
  std::vector<WorldMarkers> markers;
  std::vector<VibrationEstimate> vibration;
  EstimatorCounters counters;
};

Outputs runAll(const EstimatorConfig& ec, const std::vector<EstimatorInput>& in) {
  Estimator est(ec);
  Outputs r;
  auto take = [&](EstimatorOutputs o) {
    r.poses.insert(r.poses.end(), o.poses.begin(), o.poses.end());
    r.markers.insert(r.markers.end(), o.markers.begin(), o.markers.end());
    r.vibration.insert(r.vibration.end(), o.vibration.begin(), o.vibration.end());
  };
  for (const auto& x : in) take(est.push(x));
  take(est.flush());
  r.counters = est.counters();
  return r;
}

bool identical(const Outputs& a, const Outputs& b) {
  if (a.poses.size() != b.poses.size() || a.markers.size() != b.markers.size()) return false;
  // Per method (with references configured, foot is time-ordered with the encoders and gyro: its poses interleave
  // with the others' differently).
  const auto byMethod = [](std::vector<CartPose> v) {
    std::stable_sort(v.begin(), v.end(), [](const CartPose& p, const CartPose& q) { return p.method < q.method; });
    return v;
  };
  const std::vector<CartPose> ap = byMethod(a.poses), bp = byMethod(b.poses);
  for (size_t i = 0; i < ap.size(); ++i) {
    const CartPose &p = ap[i], &q = bp[i];
    if (p.time_us != q.time_us || p.method != q.method || p.x_m != q.x_m || p.y_m != q.y_m || p.yaw_rad != q.yaw_rad ||
        p.forward_speed_mps != q.forward_speed_mps || p.valid != q.valid)
      return false;
  }
  for (size_t i = 0; i < a.markers.size(); ++i) {
    const auto &m = a.markers[i].markers, &n = b.markers[i].markers;
    if (m.size() != n.size()) return false;
    for (size_t j = 0; j < m.size(); ++j) {
      if (m[j].visible != n[j].visible || (m[j].visible && m[j].p_m != n[j].p_m)) return false;
    }
  }
  return true;
}

struct Walk {
  sim::ScenarioConfig cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc{cfg, 21, 1700000000000000};
  EstimatorConfig ec(bool with_refs, bool enabled) const {
    EstimatorConfig e;
    e.wheels = cfg.nominal;
    if (with_refs) {
      for (int k = 1; k <= 5; ++k) e.vibration.stationary_labels.push_back("REF_" + std::to_string(k));
    }
    e.vibration.enabled = enabled;
    return e;
  }
};

}  // namespace

TEST(VibrationEstimator, NoReferenceInViewChangesNothing) {
  const Walk w;
  const auto unseen = withStationaryMarkers(w.sc, false);
  const Outputs none = runAll(w.ec(false, true), unseen);
  const Outputs off = runAll(w.ec(true, false), unseen);
  const Outputs on = runAll(w.ec(true, true), unseen);
  ASSERT_GT(none.poses.size(), 1000u);
  EXPECT_TRUE(identical(on, none));
  EXPECT_TRUE(identical(on, off));
  EXPECT_TRUE(on.vibration.empty());
  EXPECT_EQ(on.counters.vibration_frames, 0);
  // Estimated but not removed (enabled false): the methods and MARKERS_WORLD see the frames as they came.
  const auto seen = withStationaryMarkers(w.sc, true);
  const Outputs kept = runAll(w.ec(true, false), seen);
  EXPECT_TRUE(identical(kept, runAll(w.ec(false, true), seen)));
  ASSERT_FALSE(kept.vibration.empty());
  EXPECT_EQ(kept.counters.vibration_frames, static_cast<int64_t>(kept.vibration.size()));
  EXPECT_GT(kept.counters.vibration_estimates, 0);
  EXPECT_EQ(kept.counters.vibration_removed, 0);
  for (const auto& v : kept.vibration) EXPECT_FALSE(v.applied);
}

TEST(VibrationEstimator, RemovingTheShakeQuietsTheFootSpeedAndTheStillMarkers) {
  const Walk w;
  const auto in = withStationaryMarkers(w.sc, true);
  const Outputs off = runAll(w.ec(true, false), in), on = runAll(w.ec(true, true), in);
  ASSERT_FALSE(identical(on, off)) << "the shake was not removed";
  EXPECT_EQ(on.counters.vibration_removed, on.counters.vibration_estimates);
  const std::vector<sim::TruthSample> all_truth = w.sc.truth();
  std::map<int64_t, const sim::TruthSample*> truth;
  for (const auto& t : all_truth) truth[t.time_us] = &t;
  std::map<int64_t, bool> removed;
  for (const auto& v : on.vibration) removed[v.time_us] = v.applied;
  // The foot method's raw speed minus the true speed, on frames whose shake was removed.
  auto speedNoise = [&](const Outputs& r) {
    std::vector<double> e;
    for (const CartPose& p : r.poses) {
      if (p.method != Method::kFootRaw || !p.valid || !removed.count(p.time_us) || !removed[p.time_us]) continue;
      if (const auto it = truth.find(p.time_us); it != truth.end())
        e.push_back(p.forward_speed_mps - it->second->speed_mps);
    }
    return e;
  };
  const auto noise_off = speedNoise(off), noise_on = speedNoise(on);
  ASSERT_GT(noise_on.size(), 500u);
  EXPECT_LT(sd(noise_on), 0.7 * sd(noise_off)) << sd(noise_on) << " vs " << sd(noise_off) << " m/s";
  // The non-reference STILL markers in MARKERS_WORLD: their fast motion (1 s high-pass) far below the raw shake's.
  auto stillX = [](const Outputs& r) {
    std::vector<double> x;
    for (const WorldMarkers& m : r.markers) {
      for (const Marker& k : m.markers) {
        if (k.label == "STILL_3" && k.visible) x.push_back(k.p_m.x());
      }
    }
    return x;
  };
  const auto still_off = stillX(off), still_on = stillX(on);
  ASSERT_GT(still_on.size(), 200u);
  EXPECT_LT(sd(highpass(still_on)), 0.3 * sd(highpass(still_off)));
}
