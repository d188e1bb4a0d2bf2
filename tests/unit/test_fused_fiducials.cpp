// Fiducials as absolute fixes in the fused filter (core/fused.hpp, docs/fiducials.md): a fix pulls the estimate toward
// the surveyed truth and shrinks the covariance; a fiducial whose survey is wrong, or one seen where the estimate says
// the cameras cannot see it, is gated, counted and moves nothing; two fiducials in one frame fix the heading; the
// motion between a frame and the encoder step that applies it is accounted for; no survey changes nothing.
#include "mocart/core/fused.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/core/state_bytes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

using namespace mocart;

namespace {

constexpr double kDt = 0.01;  // 100 Hz encoders, gyro and mocap

/// A synthetic cart (as in test_fused.cpp) that also takes mocap frames of world-fixed markers at its true pose.
struct Cart {
  WheelGeometry g;
  GyroCalibration cal;
  OdometryUncertainty u;
  FusedConfig fc;
  double arw = 2.0e-4;
  double enc_scale = 1.0;    // encoder distance / true distance (a wheel diameter the filter does not know)
  std::mt19937_64 rng{11};   // the gyro's noise
  std::mt19937_64 mrng{12};  // the mocap's (its own: frames shown to one filter only do not shift the gyro's)
  double t = 0.0, left_m = 0.0, right_m = 0.0;
  int64_t seq = 0;
  FusedFilter filter{g, cal, u, fc, FootConfig{}, true};
  double true_yaw = 0.0, true_x = 0.0, true_y = 0.0;
  std::vector<FixedMarker> world;                          // markers the cameras see: their true positions
  double shake_sd_m = 0.0;                                 // common to every marker of a frame
  std::vector<std::pair<int64_t, Eigen::Vector2d>> truth;  // the true position at every encoder step
  double marker_sd_m = 0.0;                                // each marker's own

  int64_t us() const { return static_cast<int64_t>(std::llround(t * 1e6)); }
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
    gs.time_us = us();
    gs.seq = seq;
    gs.dt_s = kDt;
    gs.delta_angle_rad = dyaw + bias * kDt + arw * std::sqrt(kDt) * n(rng);
    gs.yaw_rate_radps = gs.delta_angle_rad / kDt;
    filter.addGyro(gs);
    EncoderSample e;
    e.time_us = gs.time_us;
    e.seq = seq++;
    const double per_count = kPi * g.left_diameter_m / g.counts_per_rev;
    e.left_count = static_cast<int64_t>(std::floor(enc_scale * left_m / per_count));
    e.right_count = static_cast<int64_t>(std::floor(enc_scale * right_m / per_count));
    filter.update(e, false);
    truth.emplace_back(e.time_us, Eigen::Vector2d(true_x, true_y));
  }
  void run(double seconds, double v, double w, double bias) {
    const int n = static_cast<int>(std::llround(seconds / kDt));
    for (int i = 0; i < n; ++i) step(v, w, bias);
  }
  /// A frame at the current instant (the last encoder step's) with every marker of `world` in the cart frame.
  MocapFrame frame() {
    std::normal_distribution<double> n(0.0, 1.0);
    MocapFrame f;
    f.time_us = us();
    f.seq = f.frame_number = seq;
    const Eigen::Vector3d shake(shake_sd_m * n(mrng), shake_sd_m * n(mrng), 0.0);
    for (const FixedMarker& m : world) {
      Marker k;
      k.label = m.label;
      k.visible = true;
      k.p_m = worldToCart(true_x, true_y, true_yaw, m.world_m) + shake +
              Eigen::Vector3d(marker_sd_m * n(mrng), marker_sd_m * n(mrng), 0.0);
      f.markers.push_back(k);
    }
    return f;
  }
  double errX() const { return filter.state()(kFx) - true_x; }
  double errY() const { return filter.state()(kFy) - true_y; }
  double sd(int i) const { return std::sqrt(filter.covariance()(i, i)); }
};

/// A cluster of three markers (a 0.15 m right triangle on the floor) named FID_kk_A/B/C around (x, y) in the world.
std::vector<FixedMarker> cluster(const std::string& k, double x, double y) {
  return {FixedMarker{"FID_" + k + "_A", {x, y, 0.01}}, FixedMarker{"FID_" + k + "_B", {x + 0.15, y, 0.01}},
          FixedMarker{"FID_" + k + "_C", {x, y + 0.15, 0.01}}};
}

FiducialConfig surveyOf(const std::vector<FixedMarker>& m) {
  FiducialConfig f;
  f.markers = m;
  return f;
}

bool sameState(const FusedFilter& a, const FusedFilter& b) {
  return std::memcmp(a.state().data(), b.state().data(), sizeof(FusedFilter::Vec)) == 0 &&
         std::memcmp(a.covariance().data(), b.covariance().data(), sizeof(FusedFilter::Mat)) == 0;
}

}  // namespace

TEST(FusedFiducials, AFixPullsTheEstimateTowardTheSurveyedTruthAndShrinksTheCovariance) {
  // The wheels roll 0.4 % further than the filter believes (within its distance_scale_sd prior): after 20 m the
  // estimate is ~8 cm short. One cluster 3 m ahead, seen with the paper's moving shake (2.27 mm) and 1 mm per marker.
  Cart c;
  c.enc_scale = 1.0 - 0.004;
  c.shake_sd_m = 2.27e-3;
  c.marker_sd_m = 1e-3;
  c.run(5.0, 0.0, 0.0, 5e-4);
  c.run(20.0 / 1.25, 1.25, 0.0, 5e-4);
  const double err_before = std::hypot(c.errX(), c.errY()), sd_before = c.sd(kFx);
  ASSERT_GT(err_before, 0.06);  // the set-up: a dead-reckoning error worth fixing
  ASSERT_GT(sd_before, 0.02);
  c.world = cluster("01", c.true_x + 3.0, 0.3);
  c.filter.setFiducials(surveyOf(c.world));
  c.filter.addMocap(c.frame());
  c.step(1.25, 0.0, 5e-4);
  EXPECT_EQ(c.filter.counters().fiducial_fixes, 3);
  EXPECT_EQ(c.filter.counters().fiducial_outliers, 0);
  // The joint fix's s.d. along the track: the shake (common to the three) and the survey's 2 mm over sqrt(3), 2.7 mm.
  EXPECT_LT(c.sd(kFx), 0.004);
  EXPECT_LT(c.sd(kFy), 0.004);
  EXPECT_LT(c.sd(kFx), 0.2 * sd_before);
  EXPECT_LT(std::hypot(c.errX(), c.errY()), 0.012);  // 4 s.d. of the fix
  // It also told the filter about the wheel scale: the error after 10 m more is well under the dead reckoning's 4 cm.
  c.run(10.0 / 1.25, 1.25, 0.0, 5e-4);
  EXPECT_LT(std::abs(c.errX()), 0.025);
}

TEST(FusedFiducials, TheSmootherCarriesAFixBackWithoutAJumpBeforeIt) {
  // 20 m with the wheels 0.4 % long, then a cluster seen every round: the smoothed track before the first fix must
  // be close to the truth everywhere, including the steps between the knot before the fix and the fix (where the
  // filtered state is still the prior's), not only at the knots.
  Cart c;
  c.enc_scale = 1.0 - 0.004;
  c.run(5.0, 0.0, 0.0, 5e-4);
  c.run(20.0 / 1.25, 1.25, 0.0, 5e-4);
  const double filtered_err = std::hypot(c.errX(), c.errY());
  ASSERT_GT(filtered_err, 0.06);
  const int64_t first_fix_us = c.us() + 10000;
  c.world = cluster("01", c.true_x + 4.5, 0.3);
  c.filter.setFiducials(surveyOf(c.world));
  for (int i = 0; i < 10; ++i) c.filter.addMocap(c.frame()), c.run(0.2, 1.25, 0.0, 5e-4);
  const std::vector<CartPose> sm = c.filter.smoothed();
  ASSERT_EQ(sm.size(), c.truth.size());  // one pose per encoder step
  double worst_before = 0.0;
  for (size_t i = 1; i < sm.size(); ++i) {
    const auto& [t, p] = c.truth[i];
    ASSERT_EQ(sm[i].time_us, t);
    if (t >= first_fix_us - 1000000 && t <= first_fix_us) {
      worst_before = std::max(worst_before, std::hypot(sm[i].x_m - p.x(), sm[i].y_m - p.y()));
    }
  }
  // Over the last second before the fix the smoothed error is a few mm (the fix's, and the wheel scale it teaches
  // carried back), far under the filtered 8 cm.
  EXPECT_LT(worst_before, 0.01);
}

TEST(FusedFiducials, TheMotionBetweenTheFrameAndTheStepIsAccountedFor) {
  // A frame at one encoder step is applied at the next, 10 ms later, 12.5 mm further on: an exact survey and exact
  // markers must leave the estimate on the truth, not 12.5 mm behind it.
  Cart c;
  c.run(5.0, 0.0, 0.0, 5e-4);
  c.run(10.0 / 1.25, 1.25, 0.3, 5e-4);  // turning: the heading term matters too
  const Eigen::Vector3d at = cartToWorld(c.true_x, c.true_y, c.true_yaw, Eigen::Vector3d(2.5, 0.5, 0.0));
  c.world = cluster("01", at.x(), at.y());
  FiducialConfig f = surveyOf(c.world);
  f.position_sd_m = 1e-5;
  f.shake_sd_m = 0.0;
  c.filter.setFiducials(f);
  for (int i = 0; i < 3; ++i) {
    c.filter.addMocap(c.frame());
    c.run(0.2, 1.25, 0.3, 5e-4);
  }
  EXPECT_EQ(c.filter.counters().fiducial_fixes, 9);
  EXPECT_LT(std::hypot(c.errX(), c.errY()), 1.5e-3);
}

namespace {
/// A cart 8 m along after a standstill with cluster 01 4.5 m ahead; the survey puts FID_01_A 0.3 m too far (a knocked
/// fiducial), or, if !wrong_marker_seen, neither the survey nor the frames have FID_01_A.
std::unique_ptr<Cart> knocked(bool wrong_marker_seen,
                              double distance_scale_sd = OdometryUncertainty{}.distance_scale_sd) {
  auto c = std::make_unique<Cart>();
  c->u.distance_scale_sd = distance_scale_sd;
  c->filter = FusedFilter{c->g, c->cal, c->u, c->fc, FootConfig{}, true};
  c->shake_sd_m = 2.27e-3;
  c->marker_sd_m = 1e-3;
  c->run(5.0, 0.0, 0.0, 5e-4);
  c->run(8.0, 1.25, 0.0, 5e-4);
  std::vector<FixedMarker> truth = cluster("01", c->true_x + 4.5, 0.2);
  std::vector<FixedMarker> survey = truth;
  survey[0].world_m.x() += 0.3;
  if (!wrong_marker_seen) truth.erase(truth.begin()), survey.erase(survey.begin());
  c->world = truth;
  c->filter.setFiducials(surveyOf(survey));
  return c;
}
/// One frame with the knocked marker to a, the same frame without it to b, one step each.
void sameFrameWithAndWithout(Cart& a, Cart& b) {
  const MocapFrame fa = a.frame();
  MocapFrame fb = fa;
  fb.markers.erase(fb.markers.begin());
  a.filter.addMocap(fa);
  b.filter.addMocap(fb);
  a.step(1.25, 0.0, 5e-4);
  b.step(1.25, 0.0, 5e-4);
}
}  // namespace

TEST(FusedFiducials, AFiducialWhoseSurveyIsWrongBy30cmIsGatedCountedAndMovesNothing) {
  // Every round (0.2 s apart, 2.5 m of travel) gates FID_01_A; the filter ends bit-identical to one that never saw it.
  auto a = knocked(true), b = knocked(false);
  for (int i = 0; i < 10; ++i) {
    sameFrameWithAndWithout(*a, *b);
    a->run(0.19, 1.25, 0.0, 5e-4);
    b->run(0.19, 1.25, 0.0, 5e-4);
  }
  EXPECT_EQ(a->filter.counters().fiducial_outliers, 10);
  EXPECT_EQ(a->filter.counters().fiducial_fixes, 20);
  EXPECT_EQ(b->filter.counters().fiducial_outliers, 0);
  EXPECT_EQ(b->filter.counters().fiducial_fixes, 20);
  EXPECT_TRUE(sameState(a->filter, b->filter));

  // Seen alone (the other two hidden), it is gated against the estimate.
  MocapFrame alone = a->frame();
  for (size_t i = 1; i < alone.markers.size(); ++i) alone.markers[i].visible = false;
  Cart twin = *a;  // the same cart, without the frame
  a->filter.addMocap(alone);
  a->step(1.25, 0.0, 5e-4);
  twin.step(1.25, 0.0, 5e-4);
  EXPECT_EQ(a->filter.counters().fiducial_outliers, 11);
  EXPECT_TRUE(sameState(a->filter, twin.filter));
}

TEST(FusedFiducials, AKnockedFiducialTheEstimateCannotTellIsGatedAgainstTheOthersInItsFrame) {
  // A wheel scale prior of 5 %: 8 m along, the along-track s.d. is ~0.4 m and a 0.3 m survey error passes the gate
  // against the estimate; the other two markers of its cluster, seen in the same frame, do not predict it.
  auto a = knocked(true, 0.05), b = knocked(false, 0.05);
  ASSERT_GT(a->sd(kFx), 0.3);
  sameFrameWithAndWithout(*a, *b);
  EXPECT_EQ(a->filter.counters().fiducial_outliers, 1);
  EXPECT_EQ(a->filter.counters().fiducial_fixes, 2);
  EXPECT_TRUE(sameState(a->filter, b->filter));
}

TEST(FusedFiducials, AnEstimateAConsistentClusterDisagreesWithForFiveRoundsIsReset) {
  // The wheels roll 1.5 % further than the filter believes (five times its distance_scale_sd, set to a calibrated
  // cart's 0.3 % here: the shipped default's 2 % would see the error coming): 20 m along, the estimate is 0.3 m short
  // with an along-track s.d. of ~6 cm, so a correct cluster is beyond the gate. Its three markers agree with each
  // other: for four rounds they are outliers (a moved cluster?), at the fifth the estimate is taken as lost, its pose
  // covariance widened and the round used.
  Cart c;
  c.u.distance_scale_sd = 0.003;
  c.filter = FusedFilter{c.g, c.cal, c.u, c.fc, FootConfig{}, true};
  c.enc_scale = 1.0 - 0.015;
  c.run(5.0, 0.0, 0.0, 5e-4);
  c.run(20.0 / 1.25, 1.25, 0.0, 5e-4);
  ASSERT_GT(std::hypot(c.errX(), c.errY()), 0.25);
  const Eigen::Vector3d at = cartToWorld(c.true_x, c.true_y, c.true_yaw, Eigen::Vector3d(4.5, 0.5, 0.0));
  c.world = cluster("01", at.x(), at.y());
  c.filter.setFiducials(surveyOf(c.world));
  for (int i = 0; i < 4; ++i) c.filter.addMocap(c.frame()), c.run(0.2, 1.25, 0.0, 5e-4);
  EXPECT_EQ(c.filter.counters().fiducial_outliers, 12);
  EXPECT_EQ(c.filter.counters().fiducial_fixes, 0);
  EXPECT_EQ(c.filter.counters().fiducial_recoveries, 0);
  c.filter.addMocap(c.frame());
  c.step(1.25, 0.0, 5e-4);
  EXPECT_EQ(c.filter.counters().fiducial_recoveries, 1);
  EXPECT_EQ(c.filter.counters().fiducial_fixes, 3);
  EXPECT_LT(std::hypot(c.errX(), c.errY()), 0.03);
  // The next rounds are fixes again, not outliers.
  for (int i = 0; i < 3; ++i) c.run(0.19, 1.25, 0.0, 5e-4), c.filter.addMocap(c.frame()), c.step(1.25, 0.0, 5e-4);
  EXPECT_EQ(c.filter.counters().fiducial_fixes, 12);
  EXPECT_EQ(c.filter.counters().fiducial_outliers, 12);
  EXPECT_LT(std::hypot(c.errX(), c.errY()), 0.01);
}

TEST(FusedFiducials, AFiducialSeenWhereTheEstimateSaysItCannotBeIsGated) {
  // The survey puts the cluster 3 m behind the cart (outside the view, 0.4..5 m ahead, grown by 0.5 m); the cameras see
  // markers of those labels 3 m ahead (a relabelled or moved cluster): unseeable, counted, not used.
  Cart c;
  c.run(5.0, 0.0, 0.0, 5e-4);
  c.run(8.0, 1.25, 0.0, 5e-4);
  c.world = cluster("01", c.true_x + 3.0, 0.0);
  c.filter.setFiducials(surveyOf(cluster("01", c.true_x - 3.0, 0.0)));
  Cart twin = c;
  c.filter.addMocap(c.frame());
  c.step(1.25, 0.0, 5e-4);
  twin.step(1.25, 0.0, 5e-4);
  EXPECT_EQ(c.filter.counters().fiducial_unseeable, 3);
  EXPECT_EQ(c.filter.counters().fiducial_fixes, 0);
  EXPECT_TRUE(sameState(c.filter, twin.filter));
}

TEST(FusedFiducials, TwoFiducialsInOneFrameFixTheHeading) {
  // No standstill at the start: the heading s.d. grows with the turn-on bias s.d. (1e-3 rad/s) over 20 s. Two clusters
  // 3 m ahead, 2.4 m apart across the track: the difference of their along-track positions is the heading (the
  // common shake cancels): s.d. ~ 2 mm x sqrt(2) / 2.4 m ~ 1.2 mrad from the survey alone.
  Cart c;
  c.shake_sd_m = 2.27e-3;
  c.marker_sd_m = 1e-3;
  c.run(20.0, 1.0, 0.0, 5e-4);
  const double sd_before = c.sd(kFyaw);
  ASSERT_GT(sd_before, 0.005);
  c.world = cluster("01", c.true_x + 3.0, c.true_y + 1.2);
  const auto other = cluster("02", c.true_x + 3.0, c.true_y - 1.2);
  c.world.insert(c.world.end(), other.begin(), other.end());
  c.filter.setFiducials(surveyOf(c.world));
  c.filter.addMocap(c.frame());
  c.step(1.0, 0.0, 5e-4);
  EXPECT_EQ(c.filter.counters().fiducial_fixes, 6);
  EXPECT_LT(c.sd(kFyaw), 0.002);  // 2 mrad (0.11 deg)
  EXPECT_LT(std::abs(c.filter.state()(kFyaw) - c.true_yaw), 3 * c.sd(kFyaw) + 5e-4);
}

TEST(FusedFiducials, NoSurveyChangesNothing) {
  // Frames with FID_ labels, no survey: bit-identical to a filter that never heard of fiducials.
  Cart a, b;
  a.filter.setFiducials(FiducialConfig{});
  FiducialConfig off = surveyOf(cluster("01", 3.0, 0.0));
  off.use_fixes = false;
  Cart c;
  c.filter.setFiducials(off);
  a.world = b.world = c.world = cluster("01", 3.0, 0.0);
  for (int i = 0; i < 300; ++i) {
    const MocapFrame f = a.frame();
    a.filter.addMocap(f);
    c.filter.addMocap(f);
    a.step(i < 100 ? 0.0 : 1.0, 0.0, 5e-4);
    b.step(i < 100 ? 0.0 : 1.0, 0.0, 5e-4);
    c.step(i < 100 ? 0.0 : 1.0, 0.0, 5e-4);
  }
  EXPECT_TRUE(sameState(a.filter, b.filter));
  EXPECT_TRUE(sameState(c.filter, b.filter));
  EXPECT_EQ(a.filter.counters().fiducial_fixes + a.filter.counters().fiducial_late, 0);
}

TEST(FusedFiducials, CheckpointKeepsTheCountersAndThePendingObservations) {
  Cart c;
  c.run(5.0, 0.0, 0.0, 5e-4);
  c.world = cluster("01", 3.0, 0.0);
  c.filter.setFiducials(surveyOf(c.world));
  for (int i = 0; i < 5; ++i) c.filter.addMocap(c.frame()), c.run(0.2, 0.0, 0.0, 5e-4);
  c.filter.addMocap(c.frame());  // pending: not yet applied
  ASSERT_EQ(c.filter.counters().fiducial_fixes, 15);
  StateWriter w;
  c.filter.save(w);
  FusedFilter r{c.g, c.cal, c.u, c.fc, FootConfig{}, true};
  r.setFiducials(surveyOf(c.world));
  StateReader rd(w.data());
  ASSERT_TRUE(r.restore(rd));
  EXPECT_TRUE(rd.atEnd());
  StateWriter again;
  r.save(again);
  EXPECT_EQ(again.data(), w.data());
  EXPECT_EQ(r.counters().fiducial_fixes, 15);
}
