// Closed-path error distribution (core/loop_closure.hpp, docs/closed_path.md): the end constraint moves each pose by
// its cross-covariance with the end (checked against the closed form of a linear case), the constrained end lands
// within the constraint's noise, open sessions get no closed poses, detection, and on simulated loops the closed
// methods' error along the path is a fraction of the unconstrained ones'.
#include "mocart/core/estimator.hpp"
#include "mocart/core/fused.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/core/loop_closure.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/sim/scenario.hpp"
#include "test_sim_inputs.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

using namespace mocart;

namespace {

constexpr double kDegToRad = kPi / 180.0;

/// A straight track along x: still for still_s, then v m/s for move_s, poses every dt (all valid).
std::vector<CartPose> straightTrack(double still_s, double move_s, double v, double dt = 0.01) {
  std::vector<CartPose> t;
  const int n_still = static_cast<int>(std::llround(still_s / dt));
  const int n_move = static_cast<int>(std::llround(move_s / dt));
  double d = 0.0;
  for (int i = 0; i <= n_still + n_move; ++i) {
    CartPose p;
    p.time_us = static_cast<int64_t>(std::llround(i * dt * 1e6));
    p.method = Method::kGyro;
    if (i > n_still) d += v * dt;
    p.x_m = d;
    p.distance_m = d;
    p.forward_speed_mps = i > n_still ? v : 0.0;
    p.valid = i > 0;
    t.push_back(p);
  }
  return t;
}

/// A track around a rectangle of a x b m (counter-clockwise, sharp corners turned on the spot) ending `short_m`
/// before its start, then still for still_end_s.
std::vector<CartPose> rectangleTrack(double a, double b, double short_m, double still_end_s) {
  std::vector<CartPose> t;
  const double dt = 0.01, v = 1.0;
  CartPose p;
  p.method = Method::kGyro;
  p.valid = true;
  double time = 0.0;
  auto push = [&] {
    p.time_us = static_cast<int64_t>(std::llround(time * 1e6));
    t.push_back(p);
    time += dt;
  };
  push();
  const double sides[4] = {a, b, a, b};
  double left = 2 * (a + b) - short_m;
  for (int s = 0; s < 4 && left > 0; ++s) {
    const double len = std::min(sides[s], left);
    for (double done = 0; done + 1e-9 < len; done += v * dt) {
      p.x_m += v * dt * std::cos(p.yaw_rad);
      p.y_m += v * dt * std::sin(p.yaw_rad);
      p.distance_m += v * dt;
      p.forward_speed_mps = v;
      push();
    }
    left -= len;
    p.yaw_rad += 0.5 * kPi;
  }
  p.forward_speed_mps = 0.0;
  for (double s = 0; s < still_end_s; s += dt) push();
  return t;
}

/// RMS of the 2-D position error against the simulation's truth (same instants: encoder rate) over valid poses.
double rmsError(const std::vector<CartPose>& poses, const std::vector<sim::TruthSample>& truth) {
  std::map<int64_t, const sim::TruthSample*> at;
  for (const auto& t : truth) at[t.time_us] = &t;
  double sum = 0.0;
  int n = 0;
  for (const CartPose& p : poses) {
    auto it = at.find(p.time_us);
    if (!p.valid || it == at.end()) continue;
    sum += std::pow(p.x_m - it->second->x_m, 2) + std::pow(p.y_m - it->second->y_m, 2);
    ++n;
  }
  return n ? std::sqrt(sum / n) : kNaN;
}

/// A simulated session through the estimator in-process, then finish() (what mocart-offline does): every method's
/// poses by method.
std::map<Method, std::vector<CartPose>> runSession(const sim::Scenario& sc, const EstimatorConfig& cfg) {
  Estimator est(cfg);
  std::map<Method, std::vector<CartPose>> out;
  auto take = [&](const EstimatorOutputs& o) {
    for (const CartPose& p : o.poses) out[p.method].push_back(p);
  };
  for (EstimatorInput& in : test::simInputs(sc)) take(est.push(std::move(in)));
  take(est.flush());
  take(est.finish());
  return out;
}

/// The simulated gyro's scale error removed, as mocart-calibrate on other sessions would (docs/fused.md).
EstimatorConfig calibrated() {
  EstimatorConfig c;
  c.gyro.scale_factor = 1.0 / (1.0 + sim::GyroModel{}.scale_error);
  return c;
}

}  // namespace

TEST(LoopClosure, EndConstraintMovesTheMidpointByTheAmountItsCovariancePredicts) {
  // A straight track with two error sources only, each hand-integrable: a bias error b (heading error -sf b t, so
  // cross-track -sf b v t^2 / 2) and a wheel scale error k (along-track k d). No white noise.
  constexpr double kStill = 5.0, kMove = 100.0, kV = 1.0;
  const std::vector<CartPose> track = straightTrack(kStill, kMove, kV);
  GyroTrackModel m;
  m.scale_factor = 0.996;
  m.arw_rad_per_sqrt_s = 0.0;
  m.rrw_radps_per_sqrt_s = 0.0;
  m.roll_noise_m_per_sqrt_m = 0.0;
  m.gyro_scale_sd = 0.0;
  m.bias_sd_radps = 1.0e-4;
  m.wheel_scale_sd = 0.003;
  EndConstraint c;
  c.target = Eigen::Vector3d(100.25, -0.40, -0.006);  // where the truth says the track's end is
  c.R = Eigen::Vector3d(0.02 * 0.02, 0.02 * 0.02, std::pow(1.0 * kDegToRad, 2)).asDiagonal();
  const std::vector<CartPose> closed = closeGyroTrack(track, m, c);
  ASSERT_EQ(closed.size(), track.size());

  // The closed form: error sensitivities at time t after the start of motion.
  const double sb2 = m.bias_sd_radps * m.bias_sd_radps, sk2 = m.wheel_scale_sd * m.wheel_scale_sd;
  auto a = [&](double t) { return -m.scale_factor * t; };                  // d heading / d b
  auto cy = [&](double t) { return -m.scale_factor * kV * t * t / 2.0; };  // d y / d b
  auto dx = [&](double t) { return kV * t; };                              // d x / d k
  const double T = kMove, tm = kMove / 2.0;
  const Eigen::Vector3d hb(0.0, cy(T), a(T));  // the end's (x, y, yaw) per unit bias error
  Eigen::Matrix3d S = sb2 * hb * hb.transpose() + c.R;
  S(0, 0) += sk2 * dx(T) * dx(T);
  const CartPose& end = track.back();
  const Eigen::Vector3d nu = c.target - Eigen::Vector3d(end.x_m, end.y_m, end.yaw_rad);
  const Eigen::Vector3d w = S.inverse() * nu;
  // C_mid,end = cov(error at mid, error at end): x from k, y and yaw from b.
  const double exp_dx = sk2 * dx(tm) * dx(T) * w(0);
  const double exp_dy = sb2 * cy(tm) * hb.dot(w);
  const double exp_dyaw = sb2 * a(tm) * hb.dot(w);
  const size_t mid = static_cast<size_t>(std::llround((kStill + tm) / 0.01));
  ASSERT_NEAR(1e-6 * static_cast<double>(track[mid].time_us), kStill + tm, 1e-9);
  EXPECT_NEAR(closed[mid].x_m - track[mid].x_m, exp_dx, 1e-6 + 1e-3 * std::abs(exp_dx));
  EXPECT_NEAR(closed[mid].y_m - track[mid].y_m, exp_dy, 1e-6 + 1e-3 * std::abs(exp_dy));
  EXPECT_NEAR(closed[mid].yaw_rad - track[mid].yaw_rad, exp_dyaw, 1e-8 + 1e-3 * std::abs(exp_dyaw));
  // Not linear in time: the cross-track correction at mid is a quarter of the end's (t^2), the heading's half (t).
  const double end_dy = closed.back().y_m - track.back().y_m;
  EXPECT_NEAR((closed[mid].y_m - track[mid].y_m) / end_dy, 0.25, 1e-3);
  // Nothing moves while the cart stands at the start (no error has accumulated there).
  EXPECT_EQ(closed[100].x_m, track[100].x_m);
  EXPECT_EQ(closed[100].y_m, track[100].y_m);
  // The end lands within the constraint's s.d. of the target, and its covariance is at most the constraint's.
  EXPECT_LT(std::abs(closed.back().x_m - c.target(0)), 0.02);
  EXPECT_LT(std::abs(closed.back().y_m - c.target(1)), 0.02);
  EXPECT_LT(std::abs(closed.back().yaw_rad - c.target(2)), 1.0 * kDegToRad);
  EXPECT_LE(closed.back().covariance[0], c.R(0, 0));
  EXPECT_LE(closed.back().covariance[4], c.R(1, 1));
}

TEST(LoopClosure, TheConstraintIsBackAtTheStartWithTheNearestWholeNumberOfTurns) {
  ClosedPathConfig cfg;
  CartPose start;
  start.x_m = 1.0, start.y_m = 2.0, start.yaw_rad = 0.1;
  // One turn clockwise, 0.05 rad over, the method's heading s.d. 0.02 rad: within 3 s.d. of a whole turn.
  const EndConstraint c = endConstraint(cfg, start, 0.1 - 2 * kPi + 0.05, 0.02 * 0.02);
  EXPECT_NEAR(c.target(0), 1.0, 1e-12);
  EXPECT_NEAR(c.target(1), 2.0, 1e-12);
  EXPECT_NEAR(c.target(2), 0.1 - 2 * kPi, 1e-12);
  EXPECT_NEAR(std::sqrt(c.R(0, 0)), cfg.position_sd_m, 1e-12);
  EXPECT_NEAR(std::sqrt(c.R(2, 2)), cfg.heading_sd_deg * kDegToRad, 1e-12);
}

TEST(LoopClosure, TheHeadingIsConstrainedOnlyWhenTheNetTurnIsAWholeNumberOfTurns) {
  // The MBot square turned 262.7 deg and came back to its start; a constraint back to the start heading
  // plus whole turns pulled its heading by 97 deg. A 2 m x 2 m loop whose last corner is never turned: back at the
  // start facing 270 deg, with the track ending 0.05 m off.
  std::vector<CartPose> track = rectangleTrack(2, 2, 0.0, 2.0);
  size_t last_move = 0;
  for (size_t i = 0; i < track.size(); ++i) {
    if (track[i].forward_speed_mps > 0) last_move = i;
  }
  for (size_t i = last_move + 1; i < track.size(); ++i) track[i].yaw_rad -= 0.5 * kPi;
  for (CartPose& p : track) p.x_m += 0.05 * p.distance_m / 8.0;
  const double turn = track.back().yaw_rad - track.front().yaw_rad;
  ASSERT_NEAR(turn, 1.5 * kPi, 1e-9);
  GyroTrackModel m;
  const double var = gyroTrackEndCovariance(track, m)(2, 2);
  ASSERT_GT(var, 0.0);
  ClosedPathConfig cfg;  // heading auto
  const EndConstraint c = endConstraint(cfg, track.front(), track.back().yaw_rad, var);
  EXPECT_FALSE(c.heading.same);
  EXPECT_EQ(c.heading.reason, HeadingClosure::kNotDetected);
  EXPECT_EQ(c.heading.turns, 1);
  EXPECT_NEAR(c.heading.gap_rad, -0.5 * kPi, 1e-9);
  EXPECT_NE(describeHeading(c.heading).find("position only"), std::string::npos);
  const std::vector<CartPose> closed = closeGyroTrack(track, m, c);
  ASSERT_EQ(closed.size(), track.size());
  // The position pulled towards the start (0.035 m from it measured, from the track's 0.05 m: the model's own end
  // covariance weighs against the constraint's), the heading left nearly where the track says (the position's
  // correlation with it moves it 1.02 deg), not pulled towards a quarter turn.
  EXPECT_LT(std::hypot(closed.back().x_m, closed.back().y_m), 0.04);
  EXPECT_LT(std::abs(closed.back().yaw_rad - track.back().yaw_rad), 1.5 * kDegToRad);
  // Declared `same`, the constraint does what it is told: the heading pulled towards the whole turn (23 deg measured,
  // the rest held by the position constraint through the model's correlations): what the MBot suffered.
  ClosedPathConfig same = cfg;
  same.heading = "same";
  const EndConstraint cs = endConstraint(same, track.front(), track.back().yaw_rad, var);
  EXPECT_TRUE(cs.heading.same);
  EXPECT_EQ(cs.heading.reason, HeadingClosure::kSame);
  EXPECT_GT(std::abs(closeGyroTrack(track, m, cs).back().yaw_rad - track.back().yaw_rad), 15.0 * kDegToRad);
  // A whole loop 2 deg short of its turn, with a heading s.d. of 1.5 deg at the end: detected (2 < 3 x 1.80).
  const HeadingDecision whole = decideHeading(cfg, 0.0, 2 * kPi - 2.0 * kDegToRad, std::pow(1.5 * kDegToRad, 2));
  EXPECT_TRUE(whole.same);
  EXPECT_EQ(whole.reason, HeadingClosure::kDetected);
  EXPECT_NEAR(whole.sd_rad, std::hypot(1.5, 1.0) * kDegToRad, 1e-12);
  // The same loop, declared free: position only.
  ClosedPathConfig free = cfg;
  free.heading = "free";
  EXPECT_EQ(decideHeading(free, 0.0, 2 * kPi, 0.0).reason, HeadingClosure::kFree);
  EXPECT_FALSE(decideHeading(free, 0.0, 2 * kPi, 0.0).same);
}

TEST(LoopClosure, DetectsALoopThatReturnsAndStopsAndNotOneThatEndsFiveMetresAway) {
  ClosedPathConfig cfg;  // auto, no SESSION_INFO: detection
  const auto back = rectangleTrack(36, 20, 0.0, 5.0);
  const TrackEnd e = trackEnd(back);
  EXPECT_TRUE(e.valid);
  EXPECT_LT(e.gap_m, 0.05);
  EXPECT_NEAR(e.travel_m, 112.0, 0.1);
  EXPECT_NEAR(e.still_end_s, 5.0, 0.02);
  ClosedPathDecision d = decideClosedPath(cfg, e);
  EXPECT_TRUE(d.closed);
  EXPECT_EQ(d.reason, ClosedPathReason::kDetected);

  const auto short5 = rectangleTrack(36, 20, 5.0, 5.0);  // ends 5 m before the start
  EXPECT_NEAR(trackEnd(short5).gap_m, 5.0, 0.05);
  d = decideClosedPath(cfg, trackEnd(short5));
  EXPECT_FALSE(d.closed);
  EXPECT_EQ(d.reason, ClosedPathReason::kNotDetected);
  EXPECT_NE(describeClosedPath(d, trackEnd(short5), cfg).find("not detected"), std::string::npos);

  // Back at the start but not standing still there (the recording stopped while it rolled): not closed.
  EXPECT_FALSE(decideClosedPath(cfg, trackEnd(rectangleTrack(36, 20, 0.0, 0.0))).closed);
  // A short shuffle that never left the start: not enough travel.
  EXPECT_FALSE(decideClosedPath(cfg, trackEnd(rectangleTrack(2, 1, 0.0, 5.0))).closed);

  // SESSION_INFO decides in auto, the mode over everything.
  ClosedPathConfig said = cfg;
  said.session_closed = false;
  EXPECT_EQ(decideClosedPath(said, e).reason, ClosedPathReason::kSessionOpen);
  said.session_closed = true;
  EXPECT_EQ(decideClosedPath(said, trackEnd(short5)).reason, ClosedPathReason::kSessionClosed);
  ClosedPathConfig open = said;
  open.mode = "open";
  EXPECT_FALSE(decideClosedPath(open, e).closed);
  ClosedPathConfig closed = cfg;
  closed.mode = "closed";
  EXPECT_TRUE(decideClosedPath(closed, trackEnd(short5)).closed);
}

TEST(LoopClosure, AnOpenSessionProducesNoClosedPoses) {
  const sim::Scenario loop(sim::namedScenario("rectangle_cw"), 7031, 1'000'000'000'000);
  EstimatorConfig cfg;
  cfg.closed_path.mode = "open";
  auto poses = runSession(loop, cfg);
  EXPECT_FALSE(poses.count(Method::kGyroClosed));
  EXPECT_FALSE(poses.count(Method::kFusedClosed));
  EXPECT_TRUE(poses.count(Method::kFusedSmoothed));
  // auto, SESSION_INFO says open: none either, even though the loop returns.
  cfg.closed_path.mode = "auto";
  cfg.closed_path.session_closed = false;
  poses = runSession(loop, cfg);
  EXPECT_FALSE(poses.count(Method::kGyroClosed));
  EXPECT_FALSE(poses.count(Method::kFusedClosed));
  // auto without SESSION_INFO on a straight walk: not detected (the end is 20 m from the start).
  cfg.closed_path.session_closed.reset();
  const sim::Scenario straight(sim::namedScenario("straight_20m"), 7032, 1'000'000'000'000);
  Estimator est(cfg);
  for (EstimatorInput& in : test::simInputs(straight)) est.push(std::move(in));
  est.flush();
  for (const CartPose& p : est.finish().poses) {
    EXPECT_NE(p.method, Method::kGyroClosed);
    EXPECT_NE(p.method, Method::kFusedClosed);
  }
  const NamedCounters counters = est.methodCounters();
  const ClosedPathOutcome o = closedPathOutcomeFromCounters("gyro", counters);
  EXPECT_TRUE(o.finished);
  EXPECT_EQ(o.poses, 0);
  EXPECT_NEAR(o.end.gap_m, 20.0, 0.5);
}

TEST(LoopClosure, ClosedMethodsCutTheErrorAlongSimulatedLoops) {
  // Seeds outside the main job's protocol, detected as closed (no SESSION_INFO in-process: auto detects). The
  // nominal gyro has the simulation's bias and its +0.4 % scale error; the calibrated one the bias alone (the
  // bias-error case: a heading error growing linearly in time, the position error with the lever arm).
  // The goal: RMS down at least 3x. Measured on these seeds: nominal gyro 0.357 -> 0.043 m (8.2x),
  // fused_smoothed 0.363 -> 0.064 m (5.7x); calibrated gyro 0.186 -> 0.034 m (5.5x), fused_smoothed 0.144 -> 0.037 m
  // (3.9x).
  constexpr double kFactor = 3.0;
  for (const bool cal : {false, true}) {
    double gyro = 0, gyro_closed = 0, fused = 0, fused_closed = 0;
    int n = 0;
    for (const auto& [name, seed] : std::vector<std::pair<std::string, uint64_t>>{
             {"rectangle_cw", 7041}, {"rectangle_ccw", 7042}, {"rectangle_cw", 7043}}) {
      const sim::Scenario sc(sim::namedScenario(name), seed, 1'000'000'000'000);
      const EstimatorConfig cfg = cal ? calibrated() : EstimatorConfig{};
      const auto poses = runSession(sc, cfg);
      ASSERT_TRUE(poses.count(Method::kGyroClosed)) << name << " " << seed;
      ASSERT_TRUE(poses.count(Method::kFusedClosed)) << name << " " << seed;
      const auto truth = sc.truth();
      gyro += rmsError(poses.at(Method::kGyro), truth);
      gyro_closed += rmsError(poses.at(Method::kGyroClosed), truth);
      fused += rmsError(poses.at(Method::kFusedSmoothed), truth);
      fused_closed += rmsError(poses.at(Method::kFusedClosed), truth);
      ++n;
      // The closed ends are back at the start within the constraint's s.d.
      for (const Method m : {Method::kGyroClosed, Method::kFusedClosed}) {
        const CartPose& e = poses.at(m).back();
        EXPECT_LT(std::hypot(e.x_m, e.y_m), ClosedPathConfig{}.position_sd_m) << methodName(m) << " " << seed;
        EXPECT_LT(std::abs(std::remainder(e.yaw_rad, 2 * kPi)), ClosedPathConfig{}.heading_sd_deg * kDegToRad)
            << methodName(m) << " " << seed;
      }
    }
    EXPECT_LT(kFactor * gyro_closed, gyro)
        << (cal ? "calibrated" : "nominal") << ": gyro " << gyro / n << " m, gyro_closed " << gyro_closed / n << " m";
    EXPECT_LT(kFactor * fused_closed, fused) << (cal ? "calibrated" : "nominal") << ": fused_smoothed " << fused / n
                                             << " m, fused_closed " << fused_closed / n << " m";
  }
}

TEST(LoopClosure, FusedClosedEndsAtTheStartAndLeavesTheSmootherAlone) {
  // The fused filter's own history with the constraint: its end within the constraint's s.d.; smoothed() unchanged.
  const sim::Scenario sc(sim::namedScenario("rectangle_ccw"), 7051, 1'000'000'000'000);
  EstimatorConfig cfg = calibrated();
  FusedFilter f(cfg.wheels, cfg.gyro, cfg.uncertainty, cfg.fused, cfg.foot);
  for (EstimatorInput& in : test::simInputs(sc)) {
    if (auto* g = std::get_if<GyroSample>(&in)) f.addGyro(*g);
    if (auto* e = std::get_if<EncoderSample>(&in)) f.update(*e, false);
    if (auto* m = std::get_if<MocapFrame>(&in)) f.addMocap(*m);
  }
  const std::vector<CartPose> before = f.smoothed();
  CartPose start;
  const EndConstraint c = endConstraint(cfg.closed_path, start, f.state()(kFyaw), f.covariance()(kFyaw, kFyaw));
  ASSERT_TRUE(c.heading.same) << describeHeading(c.heading);
  const std::vector<CartPose> closed = f.closedSmoothed(c);
  const std::vector<CartPose> after = f.smoothed();
  ASSERT_EQ(closed.size(), before.size());
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < before.size(); i += 97) EXPECT_EQ(after[i].x_m, before[i].x_m);
  EXPECT_EQ(closed.back().method, Method::kFusedClosed);
  EXPECT_LT(std::hypot(closed.back().x_m, closed.back().y_m), cfg.closed_path.position_sd_m);
  EXPECT_LT(std::abs(closed.back().yaw_rad - c.target(2)), cfg.closed_path.heading_sd_deg * kDegToRad);
  // Its covariance at the end is no larger than the constraint's, and the start (exact) stays where it was.
  EXPECT_LE(closed.back().covariance[0], c.R(0, 0));
  EXPECT_NEAR(closed.front().x_m, 0.0, 1e-12);
}

TEST(LoopClosure, TheClosedMethodsAreOfflineRowsOfTheRegistry) {
  for (const auto& [name, id, channel] : std::vector<std::tuple<std::string, int, std::string>>{
           {"gyro_closed", 8, "CART_POSE_GYRO_CLOSED"}, {"fused_closed", 9, "CART_POSE_FUSED_CLOSED"}}) {
    const MethodInfo* m = methodByName(name);
    ASSERT_NE(m, nullptr) << name;
    EXPECT_EQ(static_cast<int>(m->id), id);
    EXPECT_STREQ(m->channel, channel.c_str());
    EXPECT_TRUE(m->offline_only);
    EXPECT_EQ(m->make, nullptr);  // made by gyro's and fused's finish()
    EXPECT_TRUE(endConstrained(m->id));
  }
  EXPECT_FALSE(endConstrained(Method::kFusedSmoothed));
}
