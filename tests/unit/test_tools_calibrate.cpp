// mocart-calibrate's logic: each mode recovers the simulated cart's true geometry and gyro (the simulation's error
// models are known exactly), rejects the wrong kind of session, the Allan deviation follows the theory of white and
// random-walk noise and equals allantools' oadev; the real-data section (MBot square) when the data are there.
#include "eval_run.hpp"
#include "mocart/process.hpp"
#include "mocart/sim/scenario.hpp"
#include "mocart/tools/calibrate.hpp"
#include "mocart/tools/offline.hpp"
#include "mocart/tools/real_odom.hpp"
#include "test_config_util.hpp"
#include "test_tools_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

namespace mocart::tools::calibrate {
namespace {

/// A simulated session straight from the scenario (no log), optionally without the random errors.
Session simulatedSession(const std::string& name, uint64_t seed, bool random_errors = true) {
  sim::ScenarioConfig c = sim::namedScenario(name);
  if (!random_errors) {
    c.encoders.turn_slip_sd = 0.0;
    c.encoders.roll_noise_m_per_sqrt_m = 0.0;
    c.gyro.angle_random_walk_rad_per_sqrt_s = 0.0;
    c.gyro.bias_walk_radps_per_sqrt_s = 0.0;
    c.gyro.bias_sd_radps = 0.0;
    c.gyro.bias_temp_coeff_radps_per_c = 0.0;
  }
  const sim::Scenario sc(c, seed, 1700000000000000);
  Session s;
  s.path = name;
  s.scenario = name;
  s.path_kind = c.path_kind;
  s.closed = sc.path().closed();
  s.direction = s.closed ? (c.clockwise ? 1 : -1) : 0;
  s.path_length_m = sc.path().length();
  s.encoders = sc.encoders();
  s.gyro = sc.gyro();
  for (const auto& t : sc.truth()) s.truth.push_back({t.time_us, t.x_m, t.y_m, t.yaw_rad, t.distance_m});
  return s;
}

// The simulated cart's truth (docs/simulation.md): left -0.15 %, right -0.05 %, separation +0.5 %, gyro +0.4 %.
constexpr double kTrueRatio = (1.0 - 0.0005) / (1.0 - 0.0015);
constexpr double kTrueMeanScale = 1.0 - 0.0010;
constexpr double kTrueSeparation = 1.005;
constexpr double kTrueGyroScale = 1.0 / 1.004;

TEST(Calibrate, LoopFitRecoversRatioAndWheelbaseOfSquares) {
  const std::vector<Session> loops{simulatedSession("square_10m_cw", 1, false),
                                   simulatedSession("square_10m_ccw", 2, false)};
  const WheelGeometry nominal;
  const LoopFit f = fitLoops(loops, nominal, false);
  // With the mean diameter kept, the wheelbase found is the true b/D times the nominal D.
  EXPECT_NEAR(f.ratio, kTrueRatio, 5e-5);
  EXPECT_NEAR(f.wheelbase, kTrueSeparation / kTrueMeanScale, 2e-4);
  EXPECT_LT(f.rms_after_m, 0.1 * f.rms_before_m);
  // UMBmark's closed form (first-order) agrees with the least-squares fit on squares to a tenth of the correction.
  ASSERT_TRUE(f.umbmark);
  EXPECT_NEAR(f.umb_ratio - 1.0, f.ratio - 1.0, 0.1 * std::abs(f.ratio - 1.0));
  EXPECT_NEAR(f.umb_wheelbase - 1.0, f.wheelbase - 1.0, 0.1 * std::abs(f.wheelbase - 1.0));
}

TEST(Calibrate, DistanceScaleAndGyroScaleRecoverTheTruth) {
  const WheelGeometry nominal;
  EXPECT_NEAR(fitDistanceScale({simulatedSession("straight_20m", 3, false)}, nominal, 0.0), kTrueMeanScale, 2e-4);
  // A given length is used as given: 1 % more than the truth gives a 1 % larger scale.
  const Session s = simulatedSession("straight_20m", 3, false);
  EXPECT_NEAR(fitDistanceScale({s}, nominal, 20.2) / fitDistanceScale({s}, nominal, 20.0), 1.01, 1e-9);
  Session closed = simulatedSession("square_10m_ccw", 4, false);
  closed.truth.clear();  // from the whole turns alone
  const TurnFit t = fitGyroScale({closed}, false);
  EXPECT_NEAR(t.scale_factor, kTrueGyroScale, 2e-4);
  EXPECT_EQ(t.turns.at(0), 1);
}

TEST(Calibrate, ReferenceFitRecoversWheelsAndGyro) {
  const WheelGeometry nominal;
  const ReferenceFit f = fitReference({simulatedSession("square_10m_cw", 5, false)}, nominal);
  EXPECT_NEAR(f.geometry.left_diameter_m / nominal.left_diameter_m, 1.0 - 0.0015, 3e-4);
  EXPECT_NEAR(f.geometry.right_diameter_m / nominal.right_diameter_m, 1.0 - 0.0005, 3e-4);
  EXPECT_NEAR(f.geometry.separation_m / nominal.separation_m, kTrueSeparation, 1e-3);
  EXPECT_NEAR(f.gyro_scale, kTrueGyroScale, 5e-4);
  EXPECT_GT(f.turned_deg, 350.0);
}

TEST(Calibrate, CalibratedGeometryClosesOtherLoopsBetter) {
  // The honest check, with every random error on: calibrate on 5 CW + 5 CCW rectangles (seeds 4001-4005, 5001-5005),
  // evaluate on the main job's 10 (2001-2005, 3001-3005). Wheel odometry's random floor (turn scrubbing,
  // sim.encoders.turn_slip_sd) stays: at least the systematic part, more than half of the nominal error, must go.
  std::vector<Session> cal;
  for (int i = 1; i <= 5; ++i) {
    cal.push_back(simulatedSession("rectangle_cw", 4000 + i));
    cal.push_back(simulatedSession("rectangle_ccw", 5000 + i));
  }
  const LoopFit f = fitLoops(cal, WheelGeometry{}, false);
  const WheelGeometry g = applyRatio(WheelGeometry{}, f.ratio, f.wheelbase);
  double before = 0, after = 0;
  for (int i = 1; i <= 5; ++i) {
    for (const auto& [name, seed] :
         {std::pair<const char*, int>{"rectangle_cw", 2000 + i}, {"rectangle_ccw", 3000 + i}}) {
      const Session s = simulatedSession(name, static_cast<uint64_t>(seed));
      before += sessionErrors(s, WheelGeometry{}, GyroCalibration{}, false).odom_pct;
      after += sessionErrors(s, g, GyroCalibration{}, false).odom_pct;
    }
  }
  EXPECT_LT(after, 0.5 * before);
}

TEST(Calibrate, WrongKindOfSessionIsAnInputError) {
  const Session straight = simulatedSession("straight_20m", 6, false);
  EXPECT_THROW(fitLoops({straight}, WheelGeometry{}, false), InputError);
  EXPECT_THROW(fitLoops({straight}, WheelGeometry{}, true), InputError);  // closed by fiat, but no turn
  EXPECT_THROW(fitGyroScale({straight}, false), InputError);
  EXPECT_THROW(fitDistanceScale({simulatedSession("square_10m_cw", 7, false)}, WheelGeometry{}, 0.0), InputError);
  const Session still = simulatedSession("still_30s", 8);
  EXPECT_THROW(fitDistanceScale({still}, WheelGeometry{}, 10.0), InputError);
  EXPECT_THROW(allanFromStandstill(still), InputError);  // 30 s < 100 s
  Session no_truth = straight;
  no_truth.truth.clear();
  EXPECT_THROW(fitReference({no_truth}, WheelGeometry{}), InputError);
  EXPECT_THROW(fitDistanceScale({no_truth}, WheelGeometry{}, 0.0), InputError);
}

TEST(Calibrate, CalibrationScenarioNames) {
  const sim::ScenarioConfig sq = sim::namedScenario("square_12.5m_ccw");
  EXPECT_EQ(sq.path_kind, "rectangle");
  EXPECT_FALSE(sq.clockwise);
  EXPECT_DOUBLE_EQ(sq.rect_long_m, 12.5);
  EXPECT_DOUBLE_EQ(sq.rect_short_m, 12.5);
  const sim::ScenarioConfig st = sim::namedScenario("still_600s");
  EXPECT_EQ(st.path_kind, "still");
  EXPECT_DOUBLE_EQ(st.motion.still_start_s, 600.0);
  const sim::Scenario still(st, 1, 0);
  EXPECT_NEAR(still.duration_s(), 600.0, 0.01);
  for (const char* bad : {"square_10m", "square_m_cw", "square_-3m_cw", "still_s", "still_10", "still_1xs"})
    EXPECT_THROW(sim::namedScenario(bad), std::invalid_argument) << bad;
  // Through the session config too (scenarioFor copies the side and the standstill).
  const sim::ScenarioConfig c = scenarioFor("square_10m_cw", loadSessionConfig(""), "");
  EXPECT_DOUBLE_EQ(c.rect_long_m, 10.0);
  EXPECT_DOUBLE_EQ(scenarioFor("still_90s", loadSessionConfig(""), "").motion.still_start_s, 90.0);
}

std::vector<double> whiteNoise(double sd, size_t n, uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> z(0.0, sd);
  std::vector<double> v(n);
  for (double& x : v) x = z(rng);
  return v;
}

TEST(Calibrate, AllanDeviationFollowsTheNoiseTheory) {
  const double tau0 = 0.01, arw = 2e-4, rrw = 2.5e-5;
  // White rate noise of ARW N: sigma(tau) = N / sqrt(tau).
  const std::vector<double> white = whiteNoise(arw / std::sqrt(tau0), 200000, 1);
  const AllanFit w = fitAllan(allanDeviation(white, tau0, octaveFactors(static_cast<int64_t>(white.size()))));
  EXPECT_NEAR(w.arw_rad_per_sqrt_s, arw, 0.03 * arw);
  // Plus a rate random walk K: the +1/2 line at 3 s.
  std::vector<double> both = whiteNoise(arw / std::sqrt(tau0), 200000, 2);
  const std::vector<double> steps = whiteNoise(rrw * std::sqrt(tau0), both.size(), 3);
  double walk = 0;
  for (size_t i = 0; i < both.size(); ++i) both[i] += (walk += steps[i]);
  const AllanFit f = fitAllan(allanDeviation(both, tau0, octaveFactors(static_cast<int64_t>(both.size()))));
  EXPECT_NEAR(f.arw_rad_per_sqrt_s, arw, 0.05 * arw);
  EXPECT_NEAR(f.rrw_radps_per_sqrt_s, rrw, 0.35 * rrw);  // few long clusters: a loose bound
  EXPECT_GT(f.tau_min_s, 1.0);
}

TEST(Calibrate, StandstillSessionGivesTheSimulatedGyroNoise) {
  const AllanFit f = allanFromStandstill(simulatedSession("still_300s", 9));
  EXPECT_NEAR(f.arw_rad_per_sqrt_s, 2.0e-4, 0.1 * 2.0e-4);  // sim.gyro.angle_random_walk_rad_per_sqrt_s
  EXPECT_NEAR(f.mean_rate_radps, 5e-4, 5 * 2e-4);           // turn-on bias 5e-4 +- 2e-4 rad/s
  EXPECT_GT(f.duration_s, 290.0);
}

TEST(Calibrate, AllanDeviationEqualsAllantools) {
  const std::string py = MOCART_SOURCE_DIR "/.venv/bin/python";
  if (std::system((py + " -c 'import allantools' > /dev/null 2>&1").c_str()) != 0)
    GTEST_SKIP() << "allantools is not installed in .venv (scripts/requirements.txt pins it; run scripts/setup.sh)";
  test::TempDir dir;
  const std::vector<double> rate = whiteNoise(2e-3, 5000, 4);
  const double tau0 = 0.01;
  const std::vector<int64_t> ms{1, 2, 4, 8, 16, 32, 64, 128, 256, 512};
  {
    std::ofstream o(dir.file("rate.txt"));
    o.precision(17);
    for (double r : rate) o << r << "\n";
  }
  const std::string script = dir.file("adev.py");
  {
    std::ofstream o(script);
    o << "import numpy, allantools, sys\n"
         "y = numpy.loadtxt(sys.argv[1])\n"
         "t, ad, err, n = allantools.oadev(y, rate=100.0, data_type='freq', taus=numpy.array([1,2,4,8,16,32,64,128,"
         "256,512]) * 0.01)\n"
         "for a, b in zip(t, ad): print('%.17g %.17g' % (a, b))\n";
  }
  const std::string out = dir.file("adev.out");
  ASSERT_EQ(std::system((py + " " + script + " " + dir.file("rate.txt") + " > " + out).c_str()), 0);
  const auto mine = allanDeviation(rate, tau0, ms);
  std::ifstream in(out);
  size_t k = 0;
  double tau, adev;
  while (in >> tau >> adev) {
    ASSERT_LT(k, mine.size());
    EXPECT_NEAR(mine[k].tau_s, tau, 1e-12);
    EXPECT_NEAR(mine[k].adev, adev, 1e-9 * adev) << "tau " << tau;
    ++k;
  }
  EXPECT_EQ(k, mine.size());
}

TEST(Calibrate, SessionFileHasTheFitAndKeepsTheBaseSections) {
  Result r;
  r.geometry.left_diameter_m = 0.2;
  r.geometry.separation_m = 0.61;
  r.gyro.scale_factor = 0.996;
  r.lines = {"loops: a b"};
  const std::string base =
      "# base\ncart:\n  left_wheel_diameter_m: 0.3\n  wheel_separation_m: 0.5\nestimator:\n  markers_method: odom\n"
      "gyro:\n  scale_factor: 1.1\n";
  const std::string y = sessionYaml(r, base);
  test::TempDir dir;
  {
    std::ofstream o(dir.file("s.yaml"));
    o << y;
  }
  const SessionConfig c = loadSessionConfig(dir.file("s.yaml"));  // one cart: and one gyro:, or this throws
  EXPECT_DOUBLE_EQ(c.estimator.wheels.left_diameter_m, 0.2);
  EXPECT_DOUBLE_EQ(c.estimator.wheels.separation_m, 0.61);
  EXPECT_DOUBLE_EQ(c.estimator.gyro.scale_factor, 0.996);
  EXPECT_EQ(c.estimator.markers_method, Method::kOdom);
  EXPECT_NE(y.find("#   loops: a b"), std::string::npos);
}

TEST(Calibrate, SessionFileCarriesTheFittedNoiseFiguresInTheirSections) {
  Result r;
  r.noise.uncertainty.roll_noise_m_per_sqrt_m = 0.0012;
  r.noise.fused.scrub_fraction = 0.021;
  r.noise.fused.foot_speed_noise_mps = 0.047;
  r.noise.fused.foot_speed_bias = -0.013;
  r.noise.uncertainty.distance_scale_sd = 0.0015;
  r.noise.uncertainty.gyro_scale_sd = 0.0018;
  r.noise.uncertainty.diameter_ratio_sd = 0.0007;
  r.noise.uncertainty.separation_sd = 0.0009;
  test::TempDir dir;
  // The base's own fused: block is replaced, its other estimator keys (before and after it) kept; a base without an
  // estimator: section gets one. The base's rolling noise under its old name (estimator.fused) goes: the fit's is
  // in cart:, and a file with both names would not load.
  for (const std::string& base :
       {std::string("estimator:\n  markers_method: odom\n  fused:\n    roll_noise_m_per_sqrt_m: 0.5\n    # note\n"
                    "    scrub_fraction: 0.4\n  stale_timeout_s: 7\nsim:\n  laps: 2\n"),
        std::string("sim:\n  laps: 2\n")}) {
    const std::string y = sessionYaml(r, base);
    {
      std::ofstream o(dir.file("s.yaml"));
      o << y;
    }
    const SessionConfig c = loadSessionConfig(dir.file("s.yaml"));  // one fused: block, or this throws
    const FusedConfig& f = c.estimator.fused;
    const OdometryUncertainty& u = c.estimator.uncertainty;
    EXPECT_DOUBLE_EQ(u.roll_noise_m_per_sqrt_m, 0.0012) << y;
    EXPECT_DOUBLE_EQ(f.scrub_fraction, 0.021);
    EXPECT_DOUBLE_EQ(f.foot_speed_noise_mps, 0.047);
    EXPECT_DOUBLE_EQ(f.foot_speed_bias, -0.013);
    EXPECT_DOUBLE_EQ(u.distance_scale_sd, 0.0015);
    EXPECT_DOUBLE_EQ(u.gyro_scale_sd, 0.0018);
    EXPECT_DOUBLE_EQ(u.diameter_ratio_sd, 0.0007);
    EXPECT_DOUBLE_EQ(u.separation_sd, 0.0009);
    const YAML::Node written = YAML::Load(y);
    EXPECT_EQ(written["cart"]["roll_noise_m_per_sqrt_m"].as<double>(), 0.0012) << y;
    EXPECT_EQ(written["gyro"]["scale_sd"].as<double>(), 0.0018) << y;
    EXPECT_EQ(c.sim.laps, 2);
    if (base.rfind("estimator:", 0) == 0) {
      EXPECT_EQ(c.estimator.markers_method, Method::kOdom);
      EXPECT_DOUBLE_EQ(c.estimator.stale_timeout_s, 7.0);
      EXPECT_EQ(y.find("0.4"), std::string::npos) << y;
    }
  }
}

// The written file loads back to exactly the fitted values (every digit of them) and the base's other keys, key by
// key.
TEST(Calibrate, EveryWrittenKeyLoadsBackAsFittedOrAsTheBaseHadIt) {
  Result r;
  r.geometry.left_diameter_m = 0.2 * (1 + 1.0 / 3e4);
  r.geometry.right_diameter_m = 0.2031234567891234;
  r.geometry.separation_m = 0.6 / 0.99123456789;
  r.gyro.scale_factor = 1.0 / 1.0037;
  r.gyro.arw_rad_per_sqrt_s = 1.23456789e-4 / 3;
  r.noise.uncertainty.roll_noise_m_per_sqrt_m = 0.0012 / 7;
  r.noise.fused.foot_speed_bias = -0.013 / 3;
  r.lines = {"loops: a b", "straight: c"};
  const std::string base =
      "# base\nestimator:\n  markers_method: odom\n  fused:\n    scrub_fraction: 0.4\n  foot:\n"
      "    left_markers: [LH, LT]\nsim:\n  laps: 2\n  gyro:\n    rate_hz: 200\ndrivers:\n  mocap:\n"
      "    rotation_rpy_deg: [90, 0, 0]\nlcm:\n  url: \"\"\ncart:\n  counts_per_rev: 1000\n";
  test::TempDir dir;
  {
    std::ofstream o(dir.file("base.yaml"));
    o << base;
  }
  SessionConfig expected = loadSessionConfig(dir.file("base.yaml"));
  expected.estimator.wheels = r.geometry;
  expected.estimator.gyro = r.gyro;
  expected.estimator.uncertainty = r.noise.uncertainty;
  expected.estimator.fused = r.noise.fused;
  const std::string y = sessionYaml(r, base);
  size_t keys = 0;
  EXPECT_EQ(test::writtenKeysDiffer(y, dir.file("s.yaml"), expected, &keys), "") << y;
  EXPECT_EQ(keys, 8u + 5u + 5u + 6u) << y;  // cart, gyro, estimator.fused and the base's six others
  EXPECT_EQ(loadSessionConfig(dir.file("s.yaml")).estimator.wheels.counts_per_rev, 4096);  // the fit's, not the base's
  EXPECT_EQ(y.rfind("# Calibrated by mocart-calibrate", 0), 0u) << y;
  // Without a base: the fit alone.
  EXPECT_EQ(test::writtenKeysDiffer(sessionYaml(r, ""), dir.file("t.yaml"), expected, &keys), "");
  EXPECT_EQ(keys, 18u);
}

TEST(Calibrate, ProgressCountsReadsFitsAndTableRows) {
  test::TempDir dir;
  const std::string a = dir.file("a.lcmlog"), b = dir.file("b.lcmlog");
  test::writeLog(a, test::simulated("straight_20m", 6001));
  test::writeLog(b, test::simulated("straight_20m", 6002));
  Request req;
  req.straights = {a, b, a};  // a twice: read once, one row
  std::vector<std::pair<int, int>> calls;
  req.on_progress = [&](int done, int total) { calls.emplace_back(done, total); };
  run(req);
  // 2 sessions read + 1 fit + 2 rows of the before/after table.
  const std::vector<std::pair<int, int>> want{{1, 5}, {2, 5}, {3, 5}, {4, 5}, {5, 5}};
  EXPECT_EQ(calls, want);
}

TEST(ToolsEval, CalibratedLogsGetTheirOwnColumn) {
  // One rectangle through mocart-offline twice: nominal, and with the simulation's true geometry (a perfect
  // calibration); mocart-eval --calibrated shows both, and the calibrated odometry returns closer.
  test::TempDir dir;
  const std::string raw = dir.file("raw.lcmlog"), nom = dir.file("nom.lcmlog"), cal = dir.file("cal.lcmlog");
  test::writeLog(raw, test::simulated("rectangle_cw", 2001));
  EstimatorConfig truth = loadSessionConfig("").estimator;
  truth.wheels.left_diameter_m = 0.2028952;
  truth.wheels.right_diameter_m = 0.2030984;
  truth.wheels.separation_m = 0.603;
  for (const auto& [out, cfg] :
       {std::pair<std::string, EstimatorConfig>{nom, loadSessionConfig("").estimator}, {cal, truth}}) {
    LogReader reader(raw);
    LogWriter writer(out);
    tools::offline::run(reader, writer, cfg, tools::offline::Options{});
  }
  tools::eval::Request req;
  req.logs = {nom};
  req.calibrated = {cal};
  req.calibration = "the simulation's true geometry";
  req.report_dir = dir.file("report");
  std::vector<std::pair<int, int>> progress;
  req.on_progress = [&](int done, int total) { progress.emplace_back(done, total); };
  const auto in = tools::eval::run(req);
  ASSERT_EQ(in.calibrated.size(), 1u);
  EXPECT_EQ(progress, (std::vector<std::pair<int, int>>{{1, 2}, {2, 2}}));  // the nominal log, the calibrated one
  auto odom = [](const mocart::eval::SessionResult& r) {
    for (const auto& m : r.methods)
      if (m.method == Method::kOdom) return m.return_err_pct;
    return std::nan("");
  };
  EXPECT_LT(odom(in.calibrated[0]), odom(in.protocol[0]));
  std::ifstream md(req.report_dir + "/report.md");
  std::stringstream ss;
  ss << md.rdbuf();
  EXPECT_NE(ss.str().find("## After calibration"), std::string::npos);
  EXPECT_NE(ss.str().find("the simulation's true geometry"), std::string::npos);
  // Every plot linked with its caption, and the Figures index right after the title.
  EXPECT_LT(ss.str().find("## Figures"), ss.str().find("## The paper's figures"));
  const size_t index_end = ss.str().find("<!-- /figures -->");
  ASSERT_NE(index_end, std::string::npos);
  EXPECT_LT(ss.str().find(". [Return position errors"), index_end) << ss.str().substr(0, 600);
  EXPECT_LT(ss.str().find(": stride length against distance walked"), index_end) << ss.str().substr(0, 600);
  EXPECT_NE(ss.str().find("](trajectory_closed_cw_0.png)"), std::string::npos);
  std::ifstream js(req.report_dir + "/summary.json");
  std::stringstream sj;
  sj << js.rdbuf();
  EXPECT_NE(sj.str().find("\"calibrated_mean\""), std::string::npos);
  EXPECT_NE(tools::eval::summary(in).find("calibrated mean"), std::string::npos);
}

TEST(RealOdom, AbsentDataIsASkippedLine) {
  const auto sec = real_odom::odometryOnRealRobots("/nonexistent");
  EXPECT_TRUE(sec.figures.empty());
  ASSERT_EQ(sec.skipped.size(), 2u);  // the Maebot log and the MBot square
  for (const auto& k : sec.skipped) EXPECT_NE(k.find("absent"), std::string::npos) << k;
}

TEST(RealOdom, MbotSquareCalibratedAgainstOptiTrack) {
  const std::string data = test::sharedDataDir();
  if (data.empty() || !std::filesystem::exists(data + "/" + real_odom::kMbotSquare))
    GTEST_SKIP() << "../shared/data/" << real_odom::kMbotSquare << " is absent";
  const auto sec = real_odom::odometryOnRealRobots(data);
  for (const auto& f : sec.figures)
    std::printf("  %-55s %-17s %10.5f %s  (%s)\n", f.metric.c_str(), f.method.c_str(), f.value, f.unit.c_str(),
                f.note.c_str());
  for (const auto& k : sec.skipped) std::printf("  skipped: %s\n", k.c_str());
  auto value = [&](const std::string& metric, const std::string& method) {
    for (const auto& f : sec.figures)
      if (f.metric == metric && f.method == method) return f.value;
    ADD_FAILURE() << "no figure " << metric << " / " << method;
    return std::nan("");
  };
  // docs/real_data.md: nominal odom 3.39 %, gyro 2.39 % (the import's figures, here recomputed).
  EXPECT_NEAR(value("end error, nominal", "odom"), 3.39, 0.1);
  EXPECT_NEAR(value("end error, nominal", "gyro"), 2.39, 0.1);
  // Calibrated on the run's own increments: both must end nearer OptiTrack than nominal.
  EXPECT_LT(value("end error, calibrated", "odom"), value("end error, nominal", "odom"));
  EXPECT_LT(value("end error, calibrated", "gyro"), value("end error, nominal", "gyro"));
}

}  // namespace
}  // namespace mocart::tools::calibrate
