// The simulation: paths, exact ground truth, determinism, and the error models' documented figures.
#include "mocart/analysis/metrics.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/sim/path.hpp"
#include "mocart/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace mocart;
using namespace mocart::sim;

TEST(Path, RectangleHasTheCorridorLengthAndCloses) {
  const Path p = Path::rectangle(36, 20, 1.0, true);
  // 2 (36 + 20) minus, at each of 4 corners, 2r for the cut legs plus the quarter arc pi r / 2.
  EXPECT_NEAR(p.length(), 112.0 - 4 * (2.0 - kPi / 2), 1e-9);
  EXPECT_TRUE(p.closed());
  const PathPoint end = p.at(p.length());
  EXPECT_NEAR(end.x_m, 0.0, 1e-9);
  EXPECT_NEAR(end.y_m, 0.0, 1e-9);
  EXPECT_NEAR(end.yaw_rad, -2 * kPi, 1e-9);  // clockwise: one full right turn
  EXPECT_NEAR(Path::rectangle(36, 20, 1.0, false).at(p.length()).yaw_rad, 2 * kPi, 1e-9);
  // The first corner of the clockwise loop is at x = 18 and turns toward -y.
  EXPECT_LT(p.at(18.0 + kPi / 2).y_m, -0.5);
}

TEST(Path, ContinuousAcrossSegments) {
  const Path p = Path::rectangle(36, 20, 1.0, false);
  for (double s = 0.01; s < p.length(); s += 0.5) {
    const PathPoint a = p.at(s), b = p.at(s + 0.01);
    EXPECT_NEAR(std::hypot(b.x_m - a.x_m, b.y_m - a.y_m), 0.01, 1e-6) << "at s = " << s;
  }
}

TEST(Scenario, SameSeedGivesIdenticalDataAndAnotherSeedDoesNot) {
  const ScenarioConfig c = namedScenario("straight_20m");
  Scenario a(c, 7, 0), b(c, 7, 0), d(c, 8, 0);
  const auto ea = a.encoders(), eb = b.encoders(), ed = d.encoders();
  ASSERT_EQ(ea.size(), eb.size());
  for (size_t i = 0; i < ea.size(); ++i) {
    ASSERT_EQ(ea[i].left_count, eb[i].left_count);
    ASSERT_EQ(ea[i].right_count, eb[i].right_count);
  }
  const auto ga = a.gyro(), gb = b.gyro(), gd = d.gyro();
  for (size_t i = 0; i < ga.size(); ++i) ASSERT_EQ(ga[i].delta_angle_rad, gb[i].delta_angle_rad);  // bit for bit
  const auto ma = a.mocap(), mb = b.mocap();
  for (size_t i = 0; i < ma.size(); ++i) {
    for (size_t k = 0; k < ma[i].markers.size(); ++k) {
      ASSERT_EQ(ma[i].markers[k].visible, mb[i].markers[k].visible);
      if (ma[i].markers[k].visible) {
        ASSERT_EQ(ma[i].markers[k].p_m, mb[i].markers[k].p_m);
      }
    }
  }
  bool differs = false;
  for (size_t i = 0; i < ga.size() && !differs; ++i) differs = ga[i].delta_angle_rad != gd[i].delta_angle_rad;
  EXPECT_TRUE(differs);
}

TEST(Scenario, StraightWalkTruthEndsAtTheLengthAfterStandstills) {
  Scenario s(namedScenario("straight_20m"), 1, 0);
  const auto t = s.truth();
  EXPECT_NEAR(t.back().distance_m, 20.0, 1e-6);
  EXPECT_NEAR(t.back().x_m, 20.0, 1e-6);
  EXPECT_EQ(t.back().speed_mps, 0.0);
  // Standing still for the first 5 s: the encoders do not move (the gyro bias can be estimated).
  const auto e = s.encoders();
  for (const auto& x : e) {
    if (x.time_us > 4900000) break;
    ASSERT_EQ(x.left_count, e.front().left_count);
    ASSERT_EQ(x.right_count, e.front().right_count);
  }
}

TEST(Scenario, ShuttleMovesBackward) {
  Scenario s(namedScenario("shuttle"), 1, 0);
  const auto t = s.truth();
  double min_v = 0;
  for (const auto& x : t) min_v = std::min(min_v, x.speed_mps);
  EXPECT_LT(min_v, -0.5);
  EXPECT_NEAR(t.back().distance_m, 5.0, 1e-6);
}

TEST(Scenario, StanceFootIsStillInTheWorldApartFromSlipAndVibration) {
  ScenarioConfig c = namedScenario("straight_20m");
  c.gait.slip_mean_m = 0.0;
  c.gait.slip_sd_m = 0.0;
  c.gait.strike_vibration_m = 0.0;
  Scenario s(c, 3, 0);
  const auto t = s.truth();
  // Over consecutive truth samples in single support on the left, the left heel does not move.
  int checked = 0;
  for (size_t i = 1; i < t.size(); ++i) {
    if (t[i].stance == 1 && t[i - 1].stance == 1) {
      ASSERT_NEAR((t[i].markers[0].p_m - t[i - 1].markers[0].p_m).norm(), 0.0, 1e-9) << "at " << i;
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(Scenario, MocapNoiseMatchesThePapersFigures) {
  ScenarioConfig c = namedScenario("straight_20m");
  c.mocap.marker_dropout_per_s = 0.0;
  c.mocap.foot_occlusion_per_s = 0.0;
  Scenario s(c, 11, 0);
  const auto m = s.mocap();
  const auto t = s.truth();
  ASSERT_EQ(m.size(), t.size());
  std::vector<double> still, moving;
  for (size_t i = 0; i < m.size(); ++i) {
    const Eigen::Vector3d truth_cart = worldToCart(t[i].x_m, t[i].y_m, t[i].yaw_rad, t[i].markers[6].p_m);
    const double ex = m[i].markers[6].p_m.x() - truth_cart.x();
    if (t[i].speed_mps == 0.0 && t[i].time_us < 4000000) still.push_back(ex);
    if (std::abs(t[i].speed_mps) >= 1.25) moving.push_back(ex);
  }
  ASSERT_GT(still.size(), 300u);
  ASSERT_GT(moving.size(), 300u);
  EXPECT_NEAR(stats(still).sd, 0.024e-3, 0.004e-3);  // 0.024 mm with the cart still
  EXPECT_NEAR(stats(moving).sd, 2.27e-3, 0.35e-3);   // ~2.27 mm of vibration while moving
}

TEST(Scenario, UnknownScenarioNameIsRejected) {
  EXPECT_THROW(namedScenario("rectangle"), std::invalid_argument);
  EXPECT_THROW(namedScenario("straight_xm"), std::invalid_argument);
  EXPECT_NEAR(namedScenario("straight_35.5m").straight_length_m, 35.5, 1e-12);
}

// Real cart rates: each sensor on its own rate and phase, samples at their exact instants.
namespace {
ScenarioConfig realRates() {
  ScenarioConfig c = namedScenario("rectangle_cw");
  c.gyro.rate_hz = 1000.0;
  c.gyro.phase_s = 0.37e-3;
  c.mocap.rate_hz = 200.0;
  c.mocap.phase_s = 1.9e-3;
  c.encoders.rate_hz = 100.0;
  c.encoders.phase_s = 4.3e-3;
  return c;
}
template <class T>
int countIn(const std::vector<T>& v, int64_t from_us, int64_t to_us) {
  int n = 0;
  for (const T& s : v) n += s.time_us >= from_us && s.time_us < to_us;
  return n;
}
}  // namespace

TEST(SimRates, EverySampleIsAtPhasePlusKPeriods) {
  constexpr int64_t kStart = 1700000000000000;
  const Scenario sc(realRates(), 1, kStart);
  const auto g = sc.gyro();
  const auto e = sc.encoders();
  const auto m = sc.mocap();
  ASSERT_FALSE(g.empty());
  for (const auto& s : g) ASSERT_EQ(s.time_us - kStart, 370 + 1000 * (s.seq + 1)) << "gyro " << s.seq;
  for (const auto& s : e) ASSERT_EQ(s.time_us - kStart, 4300 + 10000 * s.seq) << "encoders " << s.seq;
  for (const auto& f : m) ASSERT_EQ(f.time_us - kStart, 1900 + 5000 * f.seq) << "mocap " << f.seq;
  for (const auto& s : g) ASSERT_NEAR(s.dt_s, 1e-3, 1e-12);
  // Whole seconds hold exactly one second's samples of each.
  for (int64_t sec : {0, 10, 60}) {
    const int64_t a = kStart + sec * 1000000, b = a + 1000000;
    // (the gyro's first sample ends its first period: 999 in the first second)
    EXPECT_EQ(countIn(g, a, b), sec == 0 ? 999 : 1000) << "gyro, second " << sec;
    EXPECT_EQ(countIn(e, a, b), 100) << "encoders, second " << sec;
    EXPECT_EQ(countIn(m, a, b), 200) << "mocap, second " << sec;
  }
}

TEST(SimRates, ARateOffTheGridStillLandsOnItsInstants) {
  ScenarioConfig c = namedScenario("straight_20m");
  c.encoders.rate_hz = 300.0;  // 3.33 ms: between the 1 ms simulation grid's points
  c.mocap.rate_hz = 120.0;
  const Scenario sc(c, 2, 0);
  for (const auto& s : sc.encoders())
    ASSERT_EQ(s.time_us, std::llround(static_cast<double>(s.seq) / 300.0 * 1e6)) << s.seq;
  for (const auto& f : sc.mocap()) ASSERT_EQ(f.time_us, std::llround(static_cast<double>(f.seq) / 120.0 * 1e6));
}

TEST(SimRates, EncodersLatchTheWheelsAtTheTrueInstant) {
  // The wheels' random slip is drawn per simulation step whatever the rate, so 100 Hz latches equal every tenth
  // 1000 Hz latch, and a 0.4 ms phase reads the wheels 40 % of the way from one 1 ms latch to the next (not at the
  // next grid point: about 8 counts per ms at cruise speed, so 1 count of tolerance tells them apart).
  ScenarioConfig c100 = namedScenario("straight_20m"), c1000 = c100, cphase = c100;
  c1000.encoders.rate_hz = 1000.0;
  cphase.encoders.phase_s = 0.4e-3;
  const auto e100 = Scenario(c100, 5, 0).encoders();
  const auto e1000 = Scenario(c1000, 5, 0).encoders();
  const auto ephase = Scenario(cphase, 5, 0).encoders();
  ASSERT_GE(e1000.size(), 10 * (e100.size() - 1));
  for (size_t k = 0; k < e100.size(); ++k) {
    ASSERT_EQ(e100[k].left_count, e1000[10 * k].left_count) << k;
    ASSERT_EQ(e100[k].right_count, e1000[10 * k].right_count) << k;
  }
  int moving = 0;
  for (size_t k = 0; k + 1 < ephase.size(); ++k) {
    const auto& a = e1000[10 * k];
    const auto& b = e1000[10 * k + 1];
    const double want = static_cast<double>(a.left_count) + 0.4 * static_cast<double>(b.left_count - a.left_count);
    ASSERT_NEAR(static_cast<double>(ephase[k].left_count), want, 1.0) << k;
    moving += b.left_count - a.left_count >= 6;
  }
  EXPECT_GT(moving, 500);  // the check ran at cruise speed, not only standing still
}

TEST(SimRates, APhaseOutsideOnePeriodIsRejected) {
  ScenarioConfig c = namedScenario("straight_20m");
  c.mocap.rate_hz = 200.0;
  c.mocap.phase_s = 5e-3;  // one whole period
  EXPECT_THROW(Scenario(c, 1, 0), std::invalid_argument);
  c.mocap.phase_s = -1e-6;
  EXPECT_THROW(Scenario(c, 1, 0), std::invalid_argument);
  c.mocap.phase_s = 4.9e-3;
  EXPECT_NO_THROW(Scenario(c, 1, 0));
}

TEST(SimMarkers, ExtraBodyMarkersLeaveEveryOtherMessageAsItWas) {
  constexpr int kExtra = 50;
  ScenarioConfig plain = namedScenario("straight_20m"), more = plain;
  more.mocap.extra_markers = kExtra;
  const Scenario a(plain, 4, 0), b(more, 4, 0);
  const auto ma = a.mocap(), mb = b.mocap();
  ASSERT_EQ(ma.size(), mb.size());
  const size_t n = Scenario::markerLabels().size();
  const auto labels = Scenario::bodyMarkerLabels(kExtra);
  EXPECT_EQ(labels.front(), "BODY_01");
  EXPECT_EQ(labels.back(), "BODY_50");
  int visible = 0, total = 0;
  for (size_t i = 0; i < ma.size(); ++i) {
    ASSERT_EQ(mb[i].markers.size(), n + kExtra);
    for (size_t j = 0; j < n; ++j) {
      const Marker &x = ma[i].markers[j], &y = mb[i].markers[j];
      ASSERT_EQ(x.visible, y.visible);
      if (x.visible) {
        ASSERT_TRUE(x.p_m == y.p_m);
        ASSERT_EQ(x.residual_m, y.residual_m);
      }
    }
    for (int j = 0; j < kExtra; ++j) {
      const Marker& mk = mb[i].markers[n + j];
      ASSERT_EQ(mk.label, labels[j]);
      ASSERT_EQ(mk.id, static_cast<int32_t>(n + j));
      ++total;
      if (!mk.visible) continue;
      ++visible;
      // On the subject's body: ahead of the cart (pelvis lead 1.6 m; a trailing foot's shank up to 0.8 m behind
      // it), within the body's width, 5 cm to 1.8 m up.
      ASSERT_GT(mk.p_m.x(), 0.7);
      ASSERT_LT(mk.p_m.x(), 2.5);
      ASSERT_LT(std::abs(mk.p_m.y()), 0.5);
      ASSERT_GT(mk.p_m.z(), 0.05);
      ASSERT_LT(mk.p_m.z(), 1.8);
    }
  }
  // Single-marker dropouts as the subject's: 0.3/s lasting 0.08 s, about 2.3 % of the time hidden.
  EXPECT_NEAR(1.0 - static_cast<double>(visible) / total, 0.3 * 0.08 / (1 + 0.3 * 0.08), 0.01);
  const auto ea = a.encoders(), eb = b.encoders();
  const auto ga = a.gyro(), gb = b.gyro();
  ASSERT_EQ(ea.size(), eb.size());
  for (size_t i = 0; i < ea.size(); ++i) ASSERT_EQ(ea[i].left_count, eb[i].left_count);
  ASSERT_EQ(ga.size(), gb.size());
  for (size_t i = 0; i < ga.size(); ++i) ASSERT_EQ(ga[i].delta_angle_rad, gb[i].delta_angle_rad);
  const auto ta = a.truth(), tb = b.truth();
  ASSERT_EQ(ta.size(), tb.size());
  EXPECT_EQ(tb.front().markers.size(), n);  // the extra markers are not in GROUND_TRUTH
}

TEST(SimLaps, LapsDriveTheClosedPathRoundAgain) {
  ScenarioConfig one = namedScenario("rectangle_cw"), three = one;
  three.laps = 3;
  const Scenario a(one, 1, 0), b(three, 1, 0);
  const auto tb = b.truth();
  const double L = b.path().length();
  EXPECT_NEAR(tb.back().distance_m, 3 * L, 1e-3);
  EXPECT_NEAR(tb.back().x_m, 0.0, 1e-3);
  EXPECT_NEAR(tb.back().y_m, 0.0, 1e-3);
  EXPECT_NEAR(tb.back().yaw_rad, -6 * kPi, 1e-6);
  // Each lap after the first takes as long as the first one's moving part (95 s on this loop) less the time the
  // first loses starting and stopping (accelerating to cruise speed and back: cruise / accel, 2.1 s).
  const double lap_s = a.duration_s() - one.motion.still_start_s - one.motion.still_end_s;
  const double more_s = lap_s - one.motion.cruise_speed_mps / one.motion.accel_mps2;
  EXPECT_NEAR(b.duration_s() - a.duration_s(), 2 * more_s, 2 * 0.2);
  // Half-way round the second lap the cart is where it was half-way round the first.
  const auto ta = a.truth();
  auto at = [](const std::vector<TruthSample>& v, double s) {
    for (const auto& t : v)
      if (t.distance_m >= s) return t;
    return v.back();
  };
  const TruthSample p1 = at(ta, 0.5 * L), p2 = at(tb, 1.5 * L);
  EXPECT_NEAR(p1.x_m, p2.x_m, 0.01);
  EXPECT_NEAR(p1.y_m, p2.y_m, 0.01);
  EXPECT_NEAR(p1.yaw_rad - 2 * kPi, p2.yaw_rad, 1e-3);  // clockwise: one more turn right
  ScenarioConfig straight = namedScenario("straight_20m");
  straight.laps = 2;
  EXPECT_THROW(Scenario(straight, 1, 0), std::invalid_argument);
}
