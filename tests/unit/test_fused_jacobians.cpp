// Every transition and measurement model of the fused filter (fused_models.hpp), of the foot-referenced method's
// speed filter (kalman.hpp) and of the gyro track's error model and end constraint (loop_closure.hpp) against its
// own function: column j of the analytic Jacobian J against the forward difference (f(x + h e_j) - f(x)) / h, at
// several random states. h is kStep max(1, |x_j|); the difference's own error, h |f''| / 2 plus the rounding
// 2 ulp(f) / h, stays below about 1e-6 (1 + |J_ij|) for the ranges drawn here (the largest: a fiducial metres away
// turned through a heading of up to 10 rad), so an entry passes within kTolerance (1 + |J_ij|), kTolerance = 1e-5.
// A wrong term (a missing factor, a sign, a wrong index) is off by far more: a 10 % error in one entry fails.
#include "mocart/core/fused_models.hpp"
#include "mocart/core/kalman.hpp"
#include "mocart/core/loop_closure.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <random>
#include <string>

namespace mocart {
namespace {

constexpr int kRandomStates = 8;     // states drawn per model
constexpr double kStep = 1e-7;       // forward-difference step, relative to max(1, |x_j|)
constexpr double kTolerance = 1e-5;  // |numeric - analytic| <= kTolerance (1 + |analytic|)

/// Checks J against forward differences of f at x, column by column.
template <class Fn>
void expectJacobian(const std::string& what, const Eigen::VectorXd& x, const Eigen::MatrixXd& J, Fn f) {
  const Eigen::VectorXd f0 = f(x);
  ASSERT_EQ(J.rows(), f0.size()) << what;
  ASSERT_EQ(J.cols(), x.size()) << what;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    Eigen::VectorXd xp = x;
    xp(j) += kStep * std::max(1.0, std::abs(x(j)));
    const double h = xp(j) - x(j);  // the step actually taken
    const Eigen::VectorXd numeric = (f(xp) - f0) / h;
    for (Eigen::Index i = 0; i < f0.size(); ++i) {
      EXPECT_NEAR(numeric(i), J(i, j), kTolerance * (1.0 + std::abs(J(i, j))))
          << what << ": d f(" << i << ") / d x(" << j << ") at x = " << x.transpose();
    }
  }
}

class Draw {
 public:
  explicit Draw(unsigned seed) : rng_(seed) {}
  double operator()(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }

  /// A fused state away from the prior: every parameter error large enough for its Jacobian terms to show.
  FusedVec fusedState() {
    FusedVec x;
    x(kFx) = (*this)(-20.0, 20.0);
    x(kFy) = (*this)(-20.0, 20.0);
    x(kFyaw) = (*this)(-10.0, 10.0);  // unwrapped
    x(kFbias) = (*this)(-0.02, 0.02);
    x(kFgyroScale) = (*this)(-0.05, 0.05);
    x(kFwheelScale) = (*this)(-0.05, 0.05);
    x(kFencDrift) = (*this)(-0.01, 0.01);
    x(kFfootBias) = (*this)(-0.05, 0.05);
    x(kFencScale) = (*this)(-0.05, 0.05);
    return x;
  }

 private:
  std::mt19937 rng_;
};

// ---- The fused filter's transitions.

TEST(FusedJacobians, GyroStep) {
  Draw d(1);
  for (int n = 0; n < kRandomStates; ++n) {
    const FusedVec x = d.fusedState();
    const double angle = d(-0.5, 0.5), dt = d(0.005, 1.0), sf = d(0.9, 1.1), enc_ds = d(-0.5, 0.5);
    const FusedTransition t = fusedGyroStep(x, angle, dt, sf, enc_ds);
    expectJacobian("fusedGyroStep", x, t.F, [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      return fusedGyroStep(FusedVec(v), angle, dt, sf, enc_ds).x;
    });
    // The heading change the propagation applies, and its position the midpoint dead reckoning of Eq. 4.
    EXPECT_NEAR(t.dyaw_rad, sf * (1.0 + x(kFgyroScale)) * (angle - x(kFbias) * dt), 1e-15);
    const Planar p = deadReckonStep(Planar{x(kFx), x(kFy), x(kFyaw)}, t.ds_m, t.dyaw_rad);
    EXPECT_NEAR(t.x(kFx), p.x_m, 1e-12);
    EXPECT_NEAR(t.x(kFy), p.y_m, 1e-12);
  }
}

TEST(FusedJacobians, EncoderStepAcrossAGap) {
  Draw d(2);
  for (int n = 0; n < kRandomStates; ++n) {
    const FusedVec x = d.fusedState();
    const BodyIncrement enc{d(-0.5, 0.5), d(-0.3, 0.3)};
    expectJacobian("fusedEncoderStep", x, fusedEncoderStep(x, enc).F,
                   [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return fusedEncoderStep(FusedVec(v), enc).x; });
  }
}

TEST(FusedJacobians, StillStep) {
  Draw d(3);
  for (int n = 0; n < kRandomStates; ++n) {
    const FusedVec x = d.fusedState();
    expectJacobian("fusedStillStep", x, fusedStillStep(x).F,
                   [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return fusedStillStep(FusedVec(v)).x; });
  }
}

// The noise Jacobian G: d x' / d(ds, dyaw), the step's distance and heading change, where the noise enters.
TEST(FusedJacobians, StepNoise) {
  Draw d(4);
  for (int n = 0; n < kRandomStates; ++n) {
    const FusedVec x = d.fusedState();
    const double enc_ds = d(-0.5, 0.5);
    const Eigen::Vector2d u((1.0 + x(kFwheelScale)) * enc_ds, d(-0.3, 0.3));
    expectJacobian("fused step noise G", u, fused_detail::arcStep(x, u(kNoiseDs), u(kNoiseDyaw), enc_ds).G,
                   [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
                     return fused_detail::arcStep(x, v(kNoiseDs), v(kNoiseDyaw), enc_ds).x;
                   });
  }
}

// The filter propagates with exactly these transitions: a moving step with gyro data is the gyro step, the first
// step after a restore the encoder step.
TEST(FusedJacobians, FilterPropagatesWithTheModels) {
  const WheelGeometry wheels;
  const GyroCalibration gyro;
  FusedFilter f(wheels, gyro, OdometryUncertainty{}, FusedConfig{}, FootConfig{}, false);
  EncoderSample e;
  e.time_us = 1'000'000;
  f.update(e, false);
  GyroSample g;
  g.yaw_rate_radps = 0.2, g.delta_angle_rad = 0.002, g.dt_s = 0.01;
  ASSERT_TRUE(f.addGyro(g));
  const FusedVec x0 = f.state();
  e.time_us += 10'000, e.left_count = 40, e.right_count = 44;
  f.update(e, false);
  const BodyIncrement moved = bodyIncrement(wheelTravel(40, 44, wheels), wheels.separation_m);
  EXPECT_EQ(f.state(), fusedGyroStep(x0, g.delta_angle_rad, g.dt_s, gyro.scale_factor, moved.ds_m).x);

  StateWriter w;
  f.save(w);
  FusedFilter resumed(wheels, gyro, OdometryUncertainty{}, FusedConfig{}, FootConfig{}, false);
  StateReader r(w.data());
  ASSERT_TRUE(resumed.restore(r));
  const FusedVec x1 = resumed.state();
  e.time_us += 2'000'000, e.left_count += 3000, e.right_count += 3100;
  resumed.update(e, false);
  const BodyIncrement gap = bodyIncrement(wheelTravel(3000, 3100, wheels), wheels.separation_m);
  EXPECT_EQ(resumed.state(), fusedEncoderStep(x1, gap).x);
}

// ---- The fused filter's measurements: the innovation is z - h(x), so its derivative is -H.

TEST(FusedJacobians, ZeroVelocityUpdate) {
  Draw d(5);
  for (int n = 0; n < kRandomStates; ++n) {
    const FusedVec x = d.fusedState();
    const double angle = d(-0.01, 0.01), dt = d(0.2, 2.0);
    expectJacobian("zuptMeasurement", x, zuptMeasurement(x, angle, dt).H,
                   [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
                     return Eigen::VectorXd::Constant(1, -zuptMeasurement(FusedVec(v), angle, dt).innovation);
                   });
  }
}

TEST(FusedJacobians, EncoderHeading) {
  Draw d(6);
  for (int n = 0; n < kRandomStates; ++n) {
    const FusedVec x = d.fusedState();
    const HeadingWindow w{d(-1.0, 1.0), d(-1.0, 1.0), d(1.0, 10.0), d(1.0, 3.0)};
    const double sf = d(0.9, 1.1);
    expectJacobian("encoderHeadingMeasurement", x, encoderHeadingMeasurement(x, w, sf).H,
                   [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
                     return Eigen::VectorXd::Constant(1, -encoderHeadingMeasurement(FusedVec(v), w, sf).innovation);
                   });
  }
}

TEST(FusedJacobians, FootSpeed) {
  Draw d(7);
  for (int n = 0; n < kRandomStates; ++n) {
    const FusedVec x = d.fusedState();
    const double foot = d(0.2, 2.0), enc = d(0.2, 2.0);
    expectJacobian("footSpeedMeasurement", x, footSpeedMeasurement(x, foot, enc).H,
                   [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
                     return Eigen::VectorXd::Constant(1, -footSpeedMeasurement(FusedVec(v), foot, enc).innovation);
                   });
  }
}

TEST(FusedJacobians, FiducialFix) {
  Draw d(8);
  for (int n = 0; n < kRandomStates; ++n) {
    const FusedVec x = d.fusedState();
    const double v = d(-2.0, 2.0), w = d(-1.0, 1.0), back = d(0.0, 0.06);
    const Eigen::Vector2d marker(x(kFx) + d(-5.0, 5.0), x(kFy) + d(-5.0, 5.0));
    const auto h = [&](const Eigen::VectorXd& s) -> Eigen::VectorXd {
      return fiducialMeasurement(fiducialFrame(FusedVec(s), v, w, back), marker).predicted;
    };
    expectJacobian("fiducialMeasurement", x, fiducialMeasurement(fiducialFrame(x, v, w, back), marker).H, h);
  }
}

// ---- The foot-referenced method's speed filter.

TEST(FusedJacobians, FootFilterTransitionAndSpeed) {
  Draw d(9);
  for (int n = 0; n < kRandomStates; ++n) {
    const Eigen::Vector2d x(d(-50.0, 50.0), d(-2.0, 2.0));
    const double dt = n == 0 ? 0.0 : d(0.001, 0.5);  // the first: no time passed (identity)
    expectJacobian(
        "SpeedKalman::predictState", x, SpeedKalman::transition(dt),
        [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return SpeedKalman::predictState(Eigen::Vector2d(v), dt); });
    expectJacobian("SpeedKalman::predictSpeed", x, SpeedKalman::speedRow(),
                   [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
                     return Eigen::VectorXd::Constant(1, SpeedKalman::predictSpeed(Eigen::Vector2d(v)));
                   });
    // The filter propagates with this model.
    SpeedKalman kf(SpeedKalmanConfig{});
    kf.setState(x, Eigen::Matrix2d::Identity());
    kf.predict(dt);
    EXPECT_EQ(kf.state(), SpeedKalman::predictState(x, dt));
  }
}

// ---- The gyro track's error model (closed paths): F is the Jacobian at zero error of the step it linearises.

TEST(FusedJacobians, GyroTrackErrorStep) {
  Draw d(10);
  const GyroTrackModel m;
  for (int n = 0; n < kRandomStates; ++n) {
    CartPose a, b;
    a.time_us = 1'000'000;
    b.time_us = a.time_us + static_cast<int64_t>(d(1e3, 5e5));
    a.x_m = d(-20.0, 20.0), a.y_m = d(-20.0, 20.0), a.yaw_rad = d(-10.0, 10.0), a.distance_m = d(0.0, 100.0);
    b.yaw_rad = a.yaw_rad + d(-0.5, 0.5), b.distance_m = a.distance_m + d(-0.5, 0.5);
    GyroTrackModel mm = m;
    mm.scale_factor = d(0.9, 1.1);
    const GyroTrackVec zero = GyroTrackVec::Zero();
    expectJacobian("gyroTrackStep (ds " + std::to_string(b.distance_m - a.distance_m) + " m, dyaw " +
                       std::to_string(b.yaw_rad - a.yaw_rad) + " rad, at yaw " + std::to_string(a.yaw_rad) + ")",
                   zero, gyroTrackStep(a, b, mm).F, [&](const Eigen::VectorXd& e) -> Eigen::VectorXd {
                     return gyroTrackErrorStep(a, b, mm, GyroTrackVec(e));
                   });
    // No error at a and none in the parameters: the truth is the track.
    EXPECT_LT(gyroTrackErrorStep(a, b, mm, zero).norm(), 1e-12);
  }
}

// The end constraint measures the pose states (x, y, and the heading only when it is constrained).
TEST(FusedJacobians, EndConstraint) {
  Draw d(11);
  for (bool same : {true, false}) {
    EndConstraint c;
    c.heading.same = same;
    c.target = Eigen::Vector3d(d(-1.0, 1.0), d(-1.0, 1.0), d(-7.0, 7.0));
    for (int n = 0; n < kRandomStates; ++n) {
      const FusedVec x = d.fusedState();
      const auto H = endConstraintRows<kFusedStates>(c, kFx, kFy, kFyaw);
      expectJacobian(same ? "end constraint, heading same" : "end constraint, heading free", x, H,
                     [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
                       return -endConstraintInnovation<kFusedStates>(FusedVec(v), c, H);
                     });
      const Eigen::Vector3d predicted = H * x;
      EXPECT_EQ(predicted(kEndX), x(kFx));
      EXPECT_EQ(predicted(kEndY), x(kFy));
      EXPECT_EQ(predicted(kEndYaw), same ? x(kFyaw) : 0.0);
    }
  }
}

}  // namespace
}  // namespace mocart
