// Session configuration: values are read, and every mistake names the file, the key and what was expected.
#include "mocart/config.hpp"

#include "mocart/channels.hpp"
#include "mocart/config_table.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/sim_events.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <utility>
#include <vector>

using namespace mocart;

namespace {
std::string writeTemp(const std::string& text) {
  char name[] = "/tmp/mocart_cfg_XXXXXX";
  const int fd = mkstemp(name);
  close(fd);
  std::ofstream(name) << text;
  return name;
}
SessionConfig loadText(const std::string& text) {
  const std::string f = writeTemp(text);
  const SessionConfig c = loadSessionConfig(f);
  std::remove(f.c_str());
  return c;
}
std::string errorOf(const std::string& text) {
  const std::string f = writeTemp(text);
  try {
    loadSessionConfig(f);
  } catch (const ConfigError& e) {
    std::remove(f.c_str());
    return e.what();
  }
  std::remove(f.c_str());
  return "";
}
}  // namespace

TEST(Config, DefaultsWithoutAFile) {
  const SessionConfig c = loadSessionConfig("");
  EXPECT_EQ(c.estimator.markers_method, Method::kFused);
  // By default the simulated cart is built as the estimator believes it to be (before sim.encoders' errors).
  EXPECT_DOUBLE_EQ(c.sim.nominal.separation_m, c.estimator.wheels.separation_m);
  EXPECT_DOUBLE_EQ(c.sim.nominal.counts_per_rev, c.estimator.wheels.counts_per_rev);
}

TEST(Config, ReadsValuesIntoTheStructs) {
  const SessionConfig c = loadText(
      "cart:\n  wheel_separation_m: 0.55\n  counts_per_rev: 2048\nestimator:\n  markers_method: odom\n"
      "  foot:\n    kalman:\n      gate_sigma: 4\nsim:\n  gyro:\n    rate_hz: 200\n");
  EXPECT_DOUBLE_EQ(c.estimator.wheels.separation_m, 0.55);
  EXPECT_DOUBLE_EQ(c.estimator.wheels.counts_per_rev, 2048);
  EXPECT_DOUBLE_EQ(c.sim.nominal.counts_per_rev, 4096);  // `cart:` is the estimator's belief, not the simulated cart
  EXPECT_EQ(c.estimator.markers_method, Method::kOdom);
  EXPECT_DOUBLE_EQ(c.estimator.foot.kalman.gate_sigma, 4.0);
  EXPECT_DOUBLE_EQ(c.sim.gyro.rate_hz, 200.0);
}

TEST(Config, SimCartIsTheSimulatedCartAndCartIsNot) {
  const SessionConfig c = loadText(
      "cart:\n  wheel_separation_m: 0.55\nsim:\n  cart:\n    left_wheel_diameter_m: 0.2\n"
      "    right_wheel_diameter_m: 0.21\n    counts_per_rev: 1024\n    wheel_separation_m: 0.62\n");
  auto geometry = [](const WheelGeometry& g) {
    return std::vector<double>{g.left_diameter_m, g.right_diameter_m, g.counts_per_rev, g.separation_m};
  };
  EXPECT_EQ(geometry(c.sim.nominal), (std::vector<double>{0.2, 0.21, 1024, 0.62}));
  EXPECT_EQ(geometry(scenarioFor("straight_20m", c).nominal), geometry(c.sim.nominal));
  EXPECT_EQ(geometry(c.estimator.wheels), (std::vector<double>{0.2032, 0.2032, 4096, 0.55}));
  const std::string e = errorOf("sim:\n  cart:\n    wheel_base_m: 0.6\n");
  EXPECT_NE(e.find("key 'sim.cart.wheel_base_m': unknown key"), std::string::npos) << e;
}

namespace {
// One simulated session (mocart-simlog's messages) through the estimator node, as the golden regression runs it.
struct SessionRun {
  std::vector<SimEvent> sensors;
  std::map<std::string, cart_pose_t> final_pose;  // by channel
};
SessionRun runSession(const std::string& yaml) {
  const SessionConfig cfg = loadText(yaml);
  const sim::Scenario sc(scenarioFor("rectangle_cw", cfg), 1, 1700000000000000);
  SessionRun run;
  run.sensors = simEvents(sc, kSimAll, 1.0);
  EstimatorNode node(cfg.estimator, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
    if (ch.rfind("CART_POSE_", 0) != 0) return;
    if (auto m = decode<cart_pose_t>(b.data(), b.size())) run.final_pose[ch] = *m;
  });
  for (const SimEvent& e : run.sensors) node.handle(e.channel, e.bytes.data(), e.bytes.size());
  node.flush();
  return run;
}
}  // namespace

// `cart:` is what the estimator believes, `sim:` what is true: a calibrated (here: mistaken) cart section changes the
// estimate, and the simulated session stays the same message for message, byte for byte.
TEST(Config, TheEstimatorsCartDoesNotMoveTheSimulatedTruth) {
  const SessionRun truth = runSession("");
  const SessionRun believed = runSession("cart:\n  counts_per_rev: 4000\n  wheel_separation_m: 0.62\n");
  ASSERT_EQ(believed.sensors.size(), truth.sensors.size());
  ASSERT_GT(truth.sensors.size(), 30000u);  // ~117 s of encoders, gyro and mocap at 100 Hz and the truth
  for (size_t i = 0; i < truth.sensors.size(); ++i) {
    ASSERT_EQ(believed.sensors[i].channel, truth.sensors[i].channel) << i;
    ASSERT_EQ(believed.sensors[i].utime, truth.sensors[i].utime) << i;
    ASSERT_EQ(believed.sensors[i].bytes, truth.sensors[i].bytes) << i << " " << truth.sensors[i].channel;
  }
  // Eq. 3 on the same counts: every wheel travel scales by 4096/4000, the heading change by that times 0.60/0.62.
  const cart_pose_t& a = truth.final_pose.at(channels::kCartPoseOdom);
  const cart_pose_t& b = believed.final_pose.at(channels::kCartPoseOdom);
  const double travel = 4096.0 / 4000.0, turn = travel * 0.60 / 0.62;
  EXPECT_GT(a.distance_m, 100.0);  // the 110 m loop
  EXPECT_NEAR(b.distance_m, a.distance_m * travel, 1e-9);
  EXPECT_NEAR(b.yaw_rad, a.yaw_rad * turn, 1e-9);
  EXPECT_NEAR(a.yaw_rad, -2 * kPi, 0.3);             // one clockwise loop
  EXPECT_GT(std::abs(b.yaw_rad - a.yaw_rad), 0.05);  // 2 pi (1 - 0.991): 0.057 rad, far beyond rounding
  // The foot method does not use the wheels at all.
  EXPECT_EQ(believed.final_pose.at(channels::kCartPoseFoot).x_m, truth.final_pose.at(channels::kCartPoseFoot).x_m);
}

TEST(Config, OutOfRangeNamesTheKeyAndTheExpectation) {
  const std::string e = errorOf("estimator:\n  stale_timeout_s: -1\n");
  EXPECT_NE(e.find("key 'estimator.stale_timeout_s'"), std::string::npos) << e;
  EXPECT_NE(e.find("expected a number in (0, 3600] (s), got -1"), std::string::npos) << e;
}

TEST(Config, WrongTypeNamesTheKey) {
  const std::string e = errorOf("cart:\n  left_wheel_diameter_m: big\n");
  EXPECT_NE(e.find("cart.left_wheel_diameter_m"), std::string::npos) << e;
  EXPECT_NE(e.find("got 'big'"), std::string::npos) << e;
}

TEST(Config, UnknownKeysAreErrors) {
  const std::string e = errorOf("estimator:\n  foot:\n    stance_max_hieght_m: 0.1\n");
  EXPECT_NE(e.find("estimator.foot.stance_max_hieght_m"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
}

TEST(Config, AnOfflineOnlyMethodCannotPlaceTheLiveMarkers) {
  // A smoother's poses exist only at the end of a recorded session: live MARKERS_WORLD would stay empty.
  for (const char* m : {"fused_smoothed", "foot_smoothed", "gyro_closed", "fused_closed"}) {
    const std::string e = errorOf(std::string("estimator:\n  markers_method: ") + m + "\n");
    EXPECT_NE(e.find("key 'estimator.markers_method': '" + std::string(m) + "' exists only at the end of a recorded"),
              std::string::npos)
        << e;
  }
}

TEST(Config, BadChoiceListsTheAllowedValues) {
  const std::string e = errorOf("estimator:\n  markers_method: lidar\n");
  EXPECT_NE(e.find("expected one of foot_raw, foot, foot_smoothed, odom, gyro, fused, fused_smoothed, gyro_closed, "
                   "fused_closed; got 'lidar'"),
            std::string::npos)
      << e;
}

TEST(Config, InvalidYamlAndMissingFileNameTheFile) {
  EXPECT_NE(errorOf("cart: [1, 2\n").find("not valid YAML"), std::string::npos);
  try {
    loadSessionConfig("/nonexistent/session.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/session.yaml");
  }
}

TEST(Config, UnknownScenarioNamesTheOption) {
  try {
    scenarioFor("figure_eight", loadSessionConfig(""));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "--sim");
  }
}

TEST(Config, TheExampleFileStatesTheBuiltInDefaults) {
  // config/session.yaml lists every key with its default: loading it must change nothing.
  const SessionConfig file = loadSessionConfig(MOCART_SOURCE_DIR "/config/session.yaml");
  const SessionConfig def = loadSessionConfig("");
  const sim::ScenarioConfig a = scenarioFor("rectangle_ccw", file), b = scenarioFor("rectangle_ccw", def);
  sim::Scenario sa(a, 3, 0), sb(b, 3, 0);
  const auto ga = sa.gyro(), gb = sb.gyro();
  const auto ea = sa.encoders(), eb = sb.encoders();
  const auto ma = sa.mocap(), mb = sb.mocap();
  ASSERT_EQ(ga.size(), gb.size());
  ASSERT_EQ(ea.size(), eb.size());
  ASSERT_EQ(ma.size(), mb.size());
  Estimator xa(file.estimator), xb(def.estimator);
  CartPose pa, pb;
  for (size_t i = 0; i < ea.size(); ++i) {
    ASSERT_EQ(ga[std::min(i, ga.size() - 1)].delta_angle_rad, gb[std::min(i, gb.size() - 1)].delta_angle_rad);
    ASSERT_EQ(ea[i].left_count, eb[i].left_count);
    if (i < ga.size()) {
      xa.push(ga[i]);
      xb.push(gb[i]);
    }
    xa.push(ea[i]);
    xb.push(eb[i]);
    for (const auto& p : xa.push(ma[i]).poses) pa = p;
    for (const auto& p : xb.push(mb[i]).poses) pb = p;
    ASSERT_EQ(pa.x_m, pb.x_m);
  }
  EXPECT_EQ(file.estimator.markers_method, def.estimator.markers_method);
  EXPECT_EQ(file.estimator.foot.left_markers, def.estimator.foot.left_markers);
  EXPECT_EQ(file.lcm_url, def.lcm_url);
  EXPECT_EQ(file.drivers.gyro.protocol, def.drivers.gyro.protocol);
  EXPECT_EQ(file.drivers.gyro.baud, def.drivers.gyro.baud);
  EXPECT_EQ(file.drivers.gyro.axis, def.drivers.gyro.axis);
  EXPECT_EQ(file.drivers.encoders.source, def.drivers.encoders.source);
  EXPECT_EQ(file.drivers.encoders.baud, def.drivers.encoders.baud);
  EXPECT_EQ(file.drivers.encoders.chardev, def.drivers.encoders.chardev);
  EXPECT_EQ(file.drivers.mocap.port, def.drivers.mocap.port);
  EXPECT_EQ(file.drivers.mocap.rotation_rpy_deg, def.drivers.mocap.rotation_rpy_deg);
  EXPECT_EQ(file.drivers.mocap.file_units, def.drivers.mocap.file_units);
}

// Found by fuzzing: 1e300 was accepted and overflowed the conversion to microseconds in the estimator.
TEST(Config, HugeTimesAreOutOfRange) {
  const std::string f = writeTemp("estimator:\n  reorder_window_s: 1e300\n");
  try {
    loadSessionConfig(f);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "estimator.reorder_window_s");
    EXPECT_EQ(std::string(e.what()),
              f + ": key 'estimator.reorder_window_s': expected a number in [0, 60] (s), got 1e300");
  }
  std::remove(f.c_str());
  EXPECT_NE(errorOf("estimator:\n  stale_timeout_s: 1e300\n")
                .find("key 'estimator.stale_timeout_s': expected a number in (0, 3600] (s), got 1e300"),
            std::string::npos);
  EXPECT_NE(errorOf("estimator:\n  stale_timeout_s: .nan\n").find("got .nan"), std::string::npos);
  EXPECT_NE(errorOf("estimator:\n  stale_timeout_s: .inf\n").find("got .inf"), std::string::npos);
  EXPECT_EQ(errorOf("estimator:\n  stale_timeout_s: 3600\n  reorder_window_s: 60\n"), "");
}

TEST(Config, AnEmptyFileGivesTheDefaults) { EXPECT_EQ(errorOf(""), ""); }

// Found by fuzzing: a key that is a list or a mapping escaped as YAML::TypedBadConversion, naming nothing.
TEST(Config, ANonScalarKeyNamesTheSectionAndTheLine) {
  const std::string f = writeTemp("cart:\n  counts_per_rev: 2048\n  ? [a, b]\n  : 1\n");
  try {
    loadSessionConfig(f);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), f);
    EXPECT_EQ(e.key(), "cart");
    EXPECT_EQ(std::string(e.what()), f + ": key 'cart': a key that is not a plain name (a list (line 3)) at line 3");
  }
  std::remove(f.c_str());
  EXPECT_NE(errorOf("{a: 1}: 2\n").find("key '(top level)': a key that is not a plain name (a mapping (line 1))"),
            std::string::npos)
      << errorOf("{a: 1}: 2\n");
}

TEST(Config, ANonScalarValueNamesTheKeyAndWhatItGot) {
  EXPECT_NE(errorOf("cart:\n  counts_per_rev: [1, 2]\n")
                .find("key 'cart.counts_per_rev': expected a number (ticks per revolution), got a list (line 2)"),
            std::string::npos);
  EXPECT_NE(errorOf("drivers:\n  gyro:\n    device: {a: 1}\n")
                .find("key 'drivers.gyro.device': expected a string, got a mapping (line 3)"),
            std::string::npos);
  EXPECT_NE(errorOf("drivers:\n  gyro:\n    raw_capture: [true]\n")
                .find("key 'drivers.gyro.raw_capture': expected true or false, got a list (line 3)"),
            std::string::npos);
  EXPECT_NE(errorOf("drivers:\n  mocap:\n    translation_m: [0, [1], 2]\n")
                .find("key 'drivers.mocap.translation_m': expected a list of numbers (m), got a list (line 3) in it"),
            std::string::npos);
  EXPECT_NE(errorOf("estimator:\n  foot:\n    left_markers: [{a: 1}]\n")
                .find("key 'estimator.foot.left_markers': expected a list of strings"),
            std::string::npos);
  EXPECT_NE(errorOf("estimator: 3\n").find("key 'estimator': expected a mapping"), std::string::npos);
  EXPECT_NE(errorOf("[1, 2]\n").find("key '(top level)': expected a mapping"), std::string::npos);
}

TEST(Config, AYamlSyntaxErrorNamesTheFileAndLine) {
  const std::string f = writeTemp("cart:\n  counts_per_rev: 2048\n  wheel_separation_m: [0.6\n");
  try {
    loadSessionConfig(f);
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), f);
    EXPECT_EQ(e.key(), "(file)");
    EXPECT_EQ(std::string(e.what()),
              f + ": key '(file)': not valid YAML at line 4, column 1: end of sequence flow not found");
  }
  std::remove(f.c_str());
}

TEST(Config, AnIntegerKeyRejectsFractionsAndHugeValues) {
  EXPECT_NE(
      errorOf("drivers:\n  mocap:\n    port: 22.5\n").find("key 'drivers.mocap.port': expected an integer, got 22.5"),
      std::string::npos);
  EXPECT_NE(errorOf("drivers:\n  mocap:\n    port: 1e12\n")
                .find("key 'drivers.mocap.port': expected a number in [1, 65535] (integer), got 1e12"),
            std::string::npos);
}

namespace {
// Every numeric leaf of config/session.yaml (scalars and lists of numbers), as key paths.
void numericLeaves(const YAML::Node& n, const std::string& path, std::vector<std::string>& out) {
  if (n.IsMap()) {
    for (const auto& kv : n)
      numericLeaves(kv.second, path.empty() ? kv.first.Scalar() : path + "." + kv.first.Scalar(), out);
    return;
  }
  double x;
  if (n.IsScalar() && YAML::convert<double>::decode(n, x)) out.push_back(path);
  if (n.IsSequence() && n.size() && n[0].IsScalar() && YAML::convert<double>::decode(n[0], x)) out.push_back(path);
}
std::string documentWith(const std::string& path, const std::string& value) {
  std::string doc, indent;
  size_t start = 0;
  for (;;) {
    const size_t dot = path.find('.', start);
    const std::string k = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (dot == std::string::npos) return doc + indent + k + ": " + value + "\n";
    doc += indent + k + ":\n";
    indent += "  ";
    start = dot + 1;
  }
}
}  // namespace

// Every numeric key has a valid range (docs/config.md): far outside it, each is rejected, naming that key.
TEST(Config, EveryNumericKeyIsBounded) {
  std::vector<std::string> keys;
  numericLeaves(YAML::LoadFile(MOCART_SOURCE_DIR "/config/session.yaml"), "", keys);
  ASSERT_GE(keys.size(), 79u);
  for (const char* k : {"sim.cart.left_wheel_diameter_m", "sim.cart.right_wheel_diameter_m", "sim.cart.counts_per_rev",
                        "sim.cart.wheel_separation_m"}) {
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << k << " is not in config/session.yaml";
  }
  for (const std::string& k : keys) {
    const bool list = k == "drivers.mocap.rotation_rpy_deg" || k == "drivers.mocap.translation_m";
    for (const char* v : {"1e300", "-1e300", "1e9", "-1e9"}) {
      const std::string value = list ? std::string("[0, ") + v + ", 0]" : v;
      const std::string e = errorOf(documentWith(k, value));
      EXPECT_NE(e.find("key '" + k + "': expected "), std::string::npos) << k << " = " << value << ": " << e;
    }
  }
}

TEST(Config, SimPhaseMustBeWithinOnePeriod) {
  EXPECT_NE(errorOf("sim:\n  mocap:\n    rate_hz: 200\n    phase_s: 0.005\n")
                .find("key 'sim.mocap.phase_s': expected 0 <= phase_s < 1/rate_hz = 0.005 s"),
            std::string::npos)
      << errorOf("sim:\n  mocap:\n    rate_hz: 200\n    phase_s: 0.005\n");
  EXPECT_NE(errorOf("sim:\n  gyro:\n    phase_s: -0.001\n").find("key 'sim.gyro.phase_s': expected a number in [0, 1]"),
            std::string::npos);
  EXPECT_NE(errorOf("sim:\n  encoders:\n    rate_hz: 1000\n    phase_s: 0.002\n").find("sim.encoders.phase_s"),
            std::string::npos);
  const SessionConfig c = loadText(
      "sim:\n  gyro:\n    rate_hz: 1000\n    phase_s: 0.00037\n  mocap:\n"
      "    extra_markers: 50\n  laps: 36\n");
  EXPECT_EQ(c.sim.gyro.phase_s, 0.00037);
  EXPECT_EQ(c.sim.mocap.extra_markers, 50);
  EXPECT_EQ(c.sim.laps, 36);
}

TEST(Config, SimExtraMarkersAndLapsAreBounded) {
  EXPECT_NE(errorOf("sim:\n  mocap:\n    extra_markers: -1\n").find("key 'sim.mocap.extra_markers': expected"),
            std::string::npos);
  EXPECT_NE(errorOf("sim:\n  mocap:\n    extra_markers: 2.5\n").find("expected an integer"), std::string::npos);
  EXPECT_NE(errorOf("sim:\n  laps: 0\n").find("key 'sim.laps': expected"), std::string::npos);
  // Laps need a closed path: the error names the key and the scenario.
  const SessionConfig c = loadText("sim:\n  laps: 2\n");
  try {
    scenarioFor("straight_20m", c);
    ADD_FAILURE() << "laps on a straight path were accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sim.laps"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("straight_20m"), std::string::npos) << e.what();
  }
  EXPECT_EQ(scenarioFor("rectangle_cw", c).laps, 2);
}

// ---- The table of parameters (config_table.hpp)

namespace {
// Every leaf of a YAML tree (scalars and lists), as key paths.
void allLeaves(const YAML::Node& n, const std::string& path, std::vector<std::string>& out) {
  if (n.IsMap()) {
    for (const auto& kv : n)
      allLeaves(kv.second, path.empty() ? kv.first.Scalar() : path + "." + kv.first.Scalar(), out);
    return;
  }
  out.push_back(path);
}
}  // namespace

TEST(ConfigTable, HasEveryKeyOfTheExampleFileAndNoOther) {
  std::vector<std::string> file;
  allLeaves(YAML::LoadFile(MOCART_SOURCE_DIR "/config/session.yaml"), "", file);
  std::vector<std::string> table;
  for (const auto& p : config::params()) table.push_back(p.key);
  std::sort(file.begin(), file.end());
  std::sort(table.begin(), table.end());
  EXPECT_EQ(std::adjacent_find(table.begin(), table.end()), table.end()) << "a key twice in the table";
  EXPECT_EQ(file, table);
}

TEST(ConfigTable, DefaultsAreTheStructsAndTheExampleFilesValues) {
  // config/session.yaml states every default: each key of it has the default-constructed struct's value.
  const SessionConfig file = loadSessionConfig(MOCART_SOURCE_DIR "/config/session.yaml"), def;
  for (const auto& p : config::params()) {
    if (p.kind == config::Kind::kSurvey) continue;
    EXPECT_EQ(YAML::Dump(config::valueOf(file, p.key)), YAML::Dump(config::valueOf(def, p.key))) << p.key;
  }
}

namespace {
// Sets a key of c to a valid value unlike the default, with every digit a double has where it is a number.
void perturb(const config::Param& p, SessionConfig& c) {
  std::visit(
      [&](auto& at) {
        auto& v = at(c);
        using T = std::decay_t<decltype(v)>;
        const double f = 0.3183098861837907;
        if constexpr (std::is_same_v<T, double> || std::is_same_v<T, int> || std::is_same_v<T, int64_t>) {
          const T old = v;
          // The rules across keys (config_table.cpp): a phase within a period, a view's far end beyond its near end,
          // a sign.
          for (const double x : {p.lo + (p.hi - p.lo) * f, 0.001 * f, 5.5 + f, -1.0}) {
            v = std::is_same_v<T, double> ? static_cast<T>(x) : static_cast<T>(std::lround(x));
            const double d = static_cast<double>(v);
            const bool in = d >= p.lo && d <= p.hi && (!p.lo_open || d > p.lo);
            if (in && v != old && (!p.check || p.check(c).empty())) return;
          }
          v = old;
          ADD_FAILURE() << p.key << ": no valid value unlike the default";
        } else if constexpr (std::is_same_v<T, bool>) {
          v = !v;
        } else if constexpr (std::is_same_v<T, std::string>) {
          v = p.kind == config::Kind::kChoice ? p.choices.back() : "a b: #c";
        } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
          v = {"L 1", "x:y", "#3", "true"};
        } else if constexpr (std::is_same_v<T, std::array<double, 3>>) {
          v = {p.lo * f, 1.0 / 3.0, p.hi * f};
        } else if constexpr (std::is_same_v<T, Method>) {
          v = Method::kOdom;
        } else if constexpr (std::is_same_v<T, std::array<bool, kNumStreams>>) {
          v = {false, true, true};
        }
      },
      p.at);
}
}  // namespace

// Each key moves its own value and no other (no two keys share a place in the structs).
TEST(ConfigTable, EachKeyMovesItsOwnValueAndNoOther) {
  const SessionConfig def;
  for (const auto& p : config::params()) {
    if (p.kind == config::Kind::kSurvey) continue;
    SessionConfig c = def;
    perturb(p, c);
    YAML::Node root;
    config::setKey(root, p.key, c);
    const SessionConfig back = loadText(config::emit(root));
    for (const auto& q : config::params()) {
      if (q.kind == config::Kind::kSurvey) continue;
      EXPECT_EQ(YAML::Dump(config::valueOf(back, q.key)), YAML::Dump(config::valueOf(q.key == p.key ? c : def, q.key)))
          << "set " << p.key << ", read " << q.key;
    }
  }
}

// Every key the table can write (all but the survey files' names) written from values unlike the defaults, with
// every digit a double has, and loaded back: the same values.
TEST(ConfigTable, EveryKeyWrittenLoadsBackTheSame) {
  SessionConfig c;
  for (const auto& p : config::params()) perturb(p, c);
  YAML::Node root;
  size_t n = 0;
  for (const auto& p : config::params()) {
    if (p.kind == config::Kind::kSurvey) continue;
    config::setKey(root, p.key, c);
    ++n;
  }
  const std::string text = config::emit(root, {"every key"});
  const std::string f = writeTemp(text);
  const SessionConfig back = loadSessionConfig(f);
  std::remove(f.c_str());
  for (const auto& p : config::params()) {
    if (p.kind == config::Kind::kSurvey) continue;
    EXPECT_EQ(YAML::Dump(config::valueOf(back, p.key)), YAML::Dump(config::valueOf(c, p.key))) << p.key << "\n" << text;
  }
  EXPECT_GT(n, 150u);
  EXPECT_EQ(back.estimator.wheels.left_diameter_m, c.estimator.wheels.left_diameter_m);
  EXPECT_NE(c.estimator.wheels.left_diameter_m, SessionConfig{}.estimator.wheels.left_diameter_m);
}

TEST(ConfigTable, NumbersAreWrittenShortestAndExact) {
  EXPECT_EQ(config::numberText(0.2032), "0.2032");
  EXPECT_EQ(config::numberText(4096), "4096");
  EXPECT_EQ(config::numberText(4.0e-5), "4e-05");
  EXPECT_EQ(config::numberText(-0.0015), "-0.0015");
  const double third = 1.0 / 3.0;
  EXPECT_EQ(std::stod(config::numberText(third)), third);
  EXPECT_THROW(config::valueOf(SessionConfig{}, "cart.wheel_base_m"), std::invalid_argument);
}

namespace {
/// A session file's text that sets dotted keys, names in the table or not (a moved key's old name).
std::string fileSetting(const std::vector<std::pair<std::string, std::string>>& keys) {
  YAML::Node root(YAML::NodeType::Map);
  for (const auto& [key, value] : keys) {
    std::vector<std::string> parts;
    for (size_t start = 0, dot = 0; dot != std::string::npos; start = dot + 1) {
      dot = key.find('.', start);
      parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    }
    std::vector<YAML::Node> chain{root};
    for (size_t i = 0; i + 1 < parts.size(); ++i) {
      YAML::Node next = chain.back()[parts[i]];
      if (!next.IsMap()) next = YAML::Node(YAML::NodeType::Map);
      chain.push_back(next);
    }
    chain.back()[parts.back()] = value;
    for (size_t i = chain.size() - 1; i > 0; --i) chain[i - 1][parts[i - 1]] = chain[i];
    root = chain.front();
  }
  return config::emit(root);
}

/// What spdlog's default logger is given while it lives ("level message" lines); the logger before it is back after.
class CapturedLog {
 public:
  CapturedLog() : before_(spdlog::default_logger()) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out_);
    sink->set_pattern("%l %v");
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("config_test_capture", sink));
  }
  ~CapturedLog() { spdlog::set_default_logger(before_); }
  std::string text() const { return out_.str(); }

 private:
  std::ostringstream out_;
  std::shared_ptr<spdlog::logger> before_;
};
}  // namespace

TEST(ConfigMovedKeys, EachMovesFromANameNotInTheTableToOneInIt) {
  ASSERT_FALSE(config::movedKeys().empty());
  for (const config::MovedKey& m : config::movedKeys()) {
    EXPECT_EQ(config::find(m.from), nullptr) << m.from;
    EXPECT_NE(config::find(m.to), nullptr) << m.to;
  }
  // What calibration leaves unknown is the estimator's belief: the simulated cart's truth has no such keys.
  for (const char* k : {"roll_noise_m_per_sqrt_m", "distance_scale_sd", "diameter_ratio_sd", "separation_sd"}) {
    EXPECT_NE(config::find(std::string("cart.") + k), nullptr) << k;
    EXPECT_EQ(config::find(std::string("sim.cart.") + k), nullptr) << k;
  }
}

TEST(ConfigMovedKeys, AnOldKeyLoadsIntoItsNewPlaceWithOneWarning) {
  for (const config::MovedKey& m : config::movedKeys()) {
    const std::string f = writeTemp(fileSetting({{m.from, "0.0123"}, {"estimator.fused.scrub_fraction", "0.03"}}));
    CapturedLog log;
    const SessionConfig c = loadSessionConfig(f);
    std::remove(f.c_str());
    EXPECT_EQ(config::valueOf(c, m.to).Scalar(), "0.0123") << m.from;
    EXPECT_DOUBLE_EQ(c.estimator.fused.scrub_fraction, 0.03);  // the old name's section is read as before
    EXPECT_EQ(log.text(), "warning " + f + ": key '" + m.from + "' is now '" + m.to +
                              "': its value was read there; rename the key in the file\n");
  }
  // Every old name at once: each value in its place, one warning each.
  std::vector<std::pair<std::string, std::string>> all;
  for (const config::MovedKey& m : config::movedKeys()) all.emplace_back(m.from, "0.0042");
  const std::string f = writeTemp(fileSetting(all));
  CapturedLog log;
  const SessionConfig c = loadSessionConfig(f);
  std::remove(f.c_str());
  for (const config::MovedKey& m : config::movedKeys()) EXPECT_EQ(config::valueOf(c, m.to).Scalar(), "0.0042");
  const std::string t = log.text();
  EXPECT_EQ(static_cast<size_t>(std::count(t.begin(), t.end(), '\n')), config::movedKeys().size()) << t;
  EXPECT_DOUBLE_EQ(c.estimator.uncertainty.distance_scale_sd, 0.0042);
  EXPECT_DOUBLE_EQ(c.estimator.uncertainty.gyro_scale_sd, 0.0042);
}

TEST(ConfigMovedKeys, BothTheOldAndTheNewNameIsAnErrorNamingTheFileAndTheKey) {
  for (const config::MovedKey& m : config::movedKeys()) {
    const std::string f = writeTemp(fileSetting({{m.to, "0.01"}, {m.from, "0.02"}}));
    try {
      loadSessionConfig(f);
      ADD_FAILURE() << m.from << ": accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), f);
      EXPECT_EQ(e.key(), m.from);
      EXPECT_EQ(std::string(e.what()), f + ": key '" + m.from + "': expected only one of this key and '" + m.to +
                                           "' (its new name), got both");
    }
    std::remove(f.c_str());
  }
}

TEST(ConfigMovedKeys, AnOldKeyIsCheckedAsTheNewOneAndNamedAsWritten) {
  const std::string e = errorOf("estimator:\n  fused:\n    gyro_scale_sd: 0.7\n");
  EXPECT_NE(e.find("key 'estimator.fused.gyro_scale_sd': expected a number in [0, 0.5] (fraction), got 0.7"),
            std::string::npos)
      << e;
  // The old names are gone from the table: a typo of one is still an unknown key.
  EXPECT_NE(errorOf("estimator:\n  fused:\n    gyro_scale_sdd: 0.01\n").find("unknown key"), std::string::npos);
}
