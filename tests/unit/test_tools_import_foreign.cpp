// mocart-import beyond the robots' LCM logs: ROS 1 bags (the dump's conversion on synthetic lines; the Husky bag in
// tests/data through .venv's rosbags, skipped when it cannot be imported), marker files as MOCAP sessions (the log
// path against real_foot's in-process run), unknown LCM logs listed, and mocart-eval's open-path scoring against a
// reference without heading.
#include "mocart/analysis/evaluation.hpp"
#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/bytes.hpp"
#include "mocart/io/import.hpp"
#include "mocart/io/marker_files.hpp"
#include "mocart/process.hpp"
#include "mocart/tools/eval_session.hpp"
#include "mocart/tools/offline.hpp"
#include "mocart/tools/real_foot.hpp"
#include "test_config_util.hpp"
#include "test_tools_util.hpp"

#include <mocart/cart_pose_t.hpp>
#include <mocart/encoders_t.hpp>
#include <mocart/ground_truth_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/mocap_frame_t.hpp>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

using namespace mocart;
using namespace mocart::tools;

namespace {

constexpr double kPi = 3.14159265358979323846;
const std::string kHuskyBag = MOCART_TEST_DATA "/husky/test1.bag";
const std::string kQualisys = MOCART_TEST_DATA "/c3d/Qualisys.c3d";

std::string odomLine(int64_t t_ns, double x, double y, double yaw) {
  std::ostringstream o;
  o.precision(17);
  o << "O " << t_ns + 400000 << " " << t_ns << " 1 " << x << " " << y << " 0 0 " << std::sin(yaw / 2) << " "
    << std::cos(yaw / 2) << " 0 0\n";
  return o.str();
}

/// The last pose of a channel in a log.
cart_pose_t lastPose(const std::string& log, const char* channel) {
  cart_pose_t out{};
  for (const auto& ev : test::readLog(log)) {
    if (ev.channel != channel) continue;
    if (auto p = decode<cart_pose_t>(ev.data.data(), ev.data.size())) out = *p;
  }
  return out;
}

}  // namespace

// A quarter circle of 10 m radius driven forward in 100 steps (odometry poses), then a fix every other step: the
// virtual encoder's counts carry the arc (distance and heading to the count's 0.1 mm), the GPS lands in east/north
// metres from the position at the first odometry stamp, without heading.
TEST(ImportBag, DumpToVirtualEncoderAndGps) {
  test::TempDir dir;
  std::string dump =
      "T /imu/data sensor_msgs/msg/Imu 0\nT /husky_velocity_controller/odom nav_msgs/msg/Odometry 101\n"
      "T /fix sensor_msgs/msg/NavSatFix 51\nT /cmd_vel geometry_msgs/msg/Twist 7\n";
  const double radius = 10.0, lat0 = 42.0, lon0 = -71.0;
  const int64_t t0 = 1000000000000000000LL;
  double e_per_deg = 0, n_per_deg = 0;
  import::toEastNorth(lat0 + 1e-3, lon0 + 1e-3, lat0, lon0, &e_per_deg, &n_per_deg);
  e_per_deg *= 1e3, n_per_deg *= 1e3;
  EXPECT_NEAR(n_per_deg, 111073.3, 0.5);  // m per degree of latitude at 42 deg (WGS84 meridian radius)
  EXPECT_NEAR(e_per_deg, 82850.8, 0.5);   // ... and of longitude (prime vertical radius x cos 42 deg)
  for (int k = 0; k <= 100; ++k) {
    const double a = 0.5 * kPi * k / 100;  // heading; the centre is at (0, radius)
    const int64_t t = t0 + k * 100000000LL;
    dump += odomLine(t, radius * std::sin(a), radius * (1 - std::cos(a)), a);
    if (k % 2 == 0) {
      std::ostringstream f;
      f.precision(17);
      // The GPS 1 m east, 2 m north of the odometry's position (its own origin), 1 ms after the odometry stamp.
      f << "F " << t + 1500000 << " " << t + 1000000 << " 1 0 " << lat0 + (2.0 + radius * (1 - std::cos(a))) / n_per_deg
        << " " << lon0 + (1.0 + radius * std::sin(a)) / e_per_deg << " 7 0.81\n";
      dump += f.str();
    }
  }
  dump += "F " + std::to_string(t0 + 5) + " " + std::to_string(t0 + 5) + " 1 -1 0 0 0 0\n";  // no fix: skipped
  dump += "E /fix TypeError: bad\nD 153\n";
  std::istringstream in(dump);
  LogWriter w(dir.file("b.log"));
  const import::BagOptions opt;
  const auto st = import::importBagDump(in, w, opt, "synthetic.bag");
  EXPECT_EQ(st.written.at(channels::kEncoders), 101);
  EXPECT_EQ(st.written.at(channels::kGroundTruth), 51);
  EXPECT_EQ(st.written.count(channels::kGyro), 0u);
  EXPECT_EQ(st.no_fix, 1);
  EXPECT_EQ(st.undecodable.at("/fix"), 1);
  EXPECT_EQ(st.topics.at("/cmd_vel").second, 7);  // listed, not imported
  const std::string rep = import::bagReport(st, import::BagOptions{});
  EXPECT_NE(rep.find("skipped  /cmd_vel geometry_msgs/msg/Twist 7 (not imported)"), std::string::npos) << rep;
  EXPECT_NE(rep.find("undecodable /fix 1"), std::string::npos) << rep;
  EXPECT_NE(rep.find("GPS without a fix (status -1): 1 skipped"), std::string::npos) << rep;
  EXPECT_NEAR(st.odom_turn_deg, 90.0, 1e-9);
  EXPECT_NEAR(st.odom_path_m, 2 * radius * std::sin(kPi / 400) * 100, 1e-9);  // the chords
  EXPECT_LT(st.odom_lateral_max_m, 1e-9);
  EXPECT_NEAR(st.gps_gap_m, std::hypot(radius, radius), 0.01);

  std::optional<encoders_t> last;
  std::vector<ground_truth_t> truth;
  for (const auto& ev : test::readLog(dir.file("b.log"))) {
    if (ev.channel == channels::kEncoders) last = decode<encoders_t>(ev.data.data(), ev.data.size());
    if (ev.channel == channels::kGroundTruth) truth.push_back(*decode<ground_truth_t>(ev.data.data(), ev.data.size()));
  }
  ASSERT_TRUE(last);
  const WheelGeometry& g = opt.virtual_wheels;
  const double per_count = kPi * g.left_diameter_m / g.counts_per_rev;
  EXPECT_NEAR(per_count, 1e-4, 1e-15);
  const double ds = 0.5 * static_cast<double>(last->left_count + last->right_count) * per_count;
  const double dyaw = static_cast<double>(last->right_count - last->left_count) * per_count / g.separation_m;
  EXPECT_NEAR(ds, st.odom_path_m, 1e-4);             // the forward steps, to a count
  EXPECT_NEAR(dyaw, 0.5 * kPi, 2e-4);                // the heading change, to two counts over the track
  EXPECT_EQ(last->utime, t0 / 1000 + 100 * 100000);  // header.stamp, us
  EXPECT_EQ(last->recv_utime, last->utime + 400);    // the bag's receive time
  ASSERT_EQ(truth.size(), 51u);
  // The origin is the GPS at the first odometry stamp (interpolated: the first fix is 1 ms later, 1.6 mm on).
  EXPECT_NEAR(truth[0].x_m, 0.0, 0.01);
  EXPECT_NEAR(truth[0].y_m, 0.0, 0.01);
  EXPECT_NEAR(truth.back().x_m, radius, 0.02);
  EXPECT_NEAR(truth.back().y_m, radius, 0.02);
  EXPECT_TRUE(std::isnan(truth.back().yaw_rad));  // the GPS has no heading
  // Path length over fixes 2 s apart: 5 chords of 18 deg.
  EXPECT_NEAR(truth.back().distance_m, 5 * 2 * radius * std::sin(kPi / 20), 0.01);

  // The session file loads with the virtual wheels.
  std::ofstream(dir.file("b.yaml")) << import::bagSessionYaml(opt, "synthetic.bag");
  const SessionConfig cfg = loadSessionConfig(dir.file("b.yaml"));
  EXPECT_NEAR(kPi * cfg.estimator.wheels.left_diameter_m / cfg.estimator.wheels.counts_per_rev, 1e-4, 1e-15);
  EXPECT_DOUBLE_EQ(cfg.estimator.wheels.separation_m, 1.0);
  SessionConfig expected;
  expected.estimator.wheels = opt.virtual_wheels;
  expected.estimator.expected = {true, true, false};  // gyro, encoders
  size_t keys = 0;
  EXPECT_EQ(test::writtenKeysDiffer(import::bagSessionYaml(opt, "synthetic.bag"), dir.file("b2.yaml"), expected, &keys),
            "");
  EXPECT_EQ(keys, 5u);
}

// A marker file's session: every written key loads back as imported (labels that need quoting included).
TEST(ImportMarkers, EveryWrittenKeyLoadsBackAsImported) {
  import::MarkerImportStats st;
  st.format = "trc";
  st.rate_hz = 120;
  st.feet_source = "labels";
  st.left = {"L HEEL", "L:TOE", "1"};
  st.right = {"R_HEEL", "#R", "true"};
  st.stance_max_height_m = 0.0412345678901234;
  SessionConfig expected;
  expected.estimator.expected = {false, false, true};  // mocap
  expected.estimator.markers_method = Method::kFoot;
  expected.estimator.foot.left_markers = st.left;
  expected.estimator.foot.right_markers = st.right;
  expected.estimator.foot.stance_max_height_m = st.stance_max_height_m;
  test::TempDir dir;
  size_t keys = 0;
  const std::string y = import::markerSessionYaml(st, "walk.trc");
  EXPECT_EQ(test::writtenKeysDiffer(y, dir.file("m.yaml"), expected, &keys), "") << y;
  EXPECT_EQ(keys, 5u);
}

TEST(ImportBag, BadDumpsAreRefusedWithTheLine) {
  test::TempDir dir;
  auto run = [&](const std::string& text) {
    std::istringstream in(text);
    LogWriter w(dir.file("x.log"));
    import::importBagDump(in, w, {}, "x.bag");
  };
  try {
    run("T /husky_velocity_controller/odom nav_msgs/msg/Odometry 2\nO 1 2 3 4\nD 1\n");
    FAIL() << "a short O line was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2: expected 8 numbers"), std::string::npos) << e.what();
  }
  EXPECT_THROW(run("T /husky_velocity_controller/odom nav_msgs/msg/Odometry 2\n"), InputError);  // no D: cut short
  EXPECT_THROW(run("T /fix sensor_msgs/msg/NavSatFix 0\nD 0\n"), InputError);                    // no odometry
  EXPECT_FALSE(import::isRosBag(kQualisys));
  EXPECT_TRUE(import::isRosBag(kHuskyBag));
}

// The Husky bag (tests/data, BSD-3) read by .venv's rosbags: every message imported, the odometry's own figures
// (MANIFEST: path 358.8 m, heading -198 deg; gyro y -206 deg), and through the estimator the odometry method
// re-integrates it (distance and heading to 0.01 m and 0.01 deg).
TEST(ImportBag, HuskyBagThroughTheEstimator) {
  const std::string py = MOCART_SOURCE_DIR "/.venv/bin/python";
  if (std::system(("'" + py + "' -c 'import rosbags' 2> /dev/null").c_str()) != 0) {
    GTEST_SKIP() << "rosbags is not installed in .venv (scripts/requirements.txt pins rosbags 0.11.9)";
  }
  test::TempDir dir;
  const import::BagOptions opt;
  const std::string dump =
      import::dumpBag(py, MOCART_SOURCE_DIR "/tools/lib/python/mocart_rosbag_dump.py", kHuskyBag, opt);
  std::istringstream in(dump);
  LogWriter w(dir.file("h.log"));
  const auto st = import::importBagDump(in, w, opt, kHuskyBag);
  EXPECT_EQ(st.written.at(channels::kEncoders), 3952);
  EXPECT_EQ(st.written.at(channels::kGyro), 11865);
  EXPECT_EQ(st.written.at(channels::kGroundTruth), 989);
  EXPECT_EQ(st.topics.size(), 3u);
  EXPECT_TRUE(st.undecodable.empty());
  EXPECT_EQ(st.stamps_held, 0);
  EXPECT_NEAR(st.odom_path_m, 358.797, 0.001);
  EXPECT_NEAR(st.odom_turn_deg, -198.40, 0.01);
  EXPECT_NEAR(st.gyro_turn_deg, -206.31, 0.01);  // same sign as the odometry: angular_velocity.y is CCW about up
  EXPECT_NEAR(st.gps_gap_m, 13.45, 0.01);        // MANIFEST: the GPS track ends 13.5 m from its start
  EXPECT_NEAR(st.gps_path_m, 357.04, 0.01);      // the fixes 2 s apart (the file fixes it: to its printed digits)
  EXPECT_NEAR(st.stamp_lag_median_ms[0], 25.15, 0.05);  // the IMU's header.stamp is 25 ms before its receipt

  std::ofstream(dir.file("h.yaml")) << import::bagSessionYaml(opt, kHuskyBag);
  {
    LogReader r(dir.file("h.log"));
    LogWriter est(dir.file("est.log"));
    const auto off = offline::run(r, est, loadSessionConfig(dir.file("h.yaml")).estimator, {});
    EXPECT_EQ(off.handled, 3952 + 11865);
  }
  const cart_pose_t odom = lastPose(dir.file("est.log"), channels::kCartPoseOdom);
  EXPECT_NEAR(odom.distance_m, st.odom_path_m, 0.01);
  EXPECT_NEAR(odom.yaw_rad * 180 / kPi, st.odom_turn_deg, 0.01);
  const eval::SessionResult res = eval::evaluate(eval::readSession(dir.file("est.log")), {});
  EXPECT_EQ(res.kind, "open");
  EXPECT_FALSE(res.truth_has_heading);
  // Against the GPS: the bag and the code fix these figures (no seed, no run-to-run spread; achieved 8.356 m, 17.468 m,
  // 116.218 deg): each tolerance is under 0.6 % of its figure, so a regression of a few per cent fails.
  for (const auto& m : res.methods) {
    if (m.method != Method::kOdom) continue;
    EXPECT_NEAR(m.rms_position_err_m, 8.36, 0.05);
    EXPECT_EQ(m.aligned_pairs, 989);  // every fix is inside the odometry method's time span
    EXPECT_NEAR(m.end_err_m.norm(), 17.47, 0.05);
    EXPECT_NEAR(m.rotation_deg, 116.2, 0.2);
  }
}

// The Qualisys walk (tests/data, MIT) as a MOCAP session, through the estimator: the foot methods' apparent motion
// with the cart still equals real_foot's in-process run of the same file (what mocart-eval --real-data prints).
TEST(ImportMarkers, QualisysLogPathEqualsInProcess) {
  test::TempDir dir;
  const drivers::MarkerFile f = drivers::readC3d(kQualisys);
  import::MarkerImportOptions opt;
  opt.still = true;
  import::MarkerImportStats st;
  {
    LogWriter w(dir.file("q.log"));
    st = import::importMarkers(f, "c3d", w, opt, kQualisys);
  }
  EXPECT_EQ(st.frames, 340);
  EXPECT_EQ(st.markers, 55);
  EXPECT_EQ(st.written.at(channels::kMocapPoints), 340);
  EXPECT_EQ(st.written.at(channels::kGroundTruth), 340);
  EXPECT_EQ(st.left, (std::vector<std::string>{"L_FCC", "L_FM1", "L_FM5"}));
  EXPECT_NEAR(st.walk_yaw_deg, 0.21, 0.01);  // QTM's X is the walking direction, to 0.2 deg
  std::ofstream(dir.file("q.yaml")) << import::markerSessionYaml(st, kQualisys);
  const SessionConfig cfg = loadSessionConfig(dir.file("q.yaml"));
  EXPECT_DOUBLE_EQ(cfg.estimator.foot.stance_max_height_m, st.stance_max_height_m);
  EXPECT_EQ(cfg.estimator.markers_method, Method::kFoot);  // MARKERS_WORLD(_SMOOTHED) from the foot method
  {
    LogReader r(dir.file("q.log"));
    LogWriter est(dir.file("est.log"));
    EXPECT_EQ(offline::run(r, est, cfg.estimator, {}).handled,
              st.written.at(channels::kMocapPoints) + st.written.at(channels::kMocapLayout));
  }
  // The same file in-process, as real_foot does it.
  std::vector<std::string> feet = st.left;
  feet.insert(feet.end(), st.right.begin(), st.right.end());
  const Eigen::Matrix3d to_cart = real_foot::alignWalkWithX(f, Eigen::Matrix3d::Identity(), feet);
  EXPECT_TRUE(to_cart.isApprox(st.to_cart, 1e-12));
  const real_foot::FootRun run =
      real_foot::runFoot(f, to_cart, real_foot::footConfigFor(f, to_cart, st.left, st.right, 0.015));
  // The log carries the positions in micrometres (MOCAP_POINTS), the in-process run the file's own: each re-anchoring
  // of the leap-frog takes a position rounded by up to 0.5 um, so the distances differ by micrometres (3.3 um raw,
  // 11.6 um filtered and smoothed, measured), never by the 0.1 mm docs/real_data.md quotes.
  constexpr double kQuantisedM = 20e-6;
  EXPECT_NEAR(lastPose(dir.file("est.log"), channels::kCartPoseFootRaw).distance_m, run.raw_m.back(), kQuantisedM);
  EXPECT_NEAR(lastPose(dir.file("est.log"), channels::kCartPoseFoot).distance_m, run.filtered_m.back(), kQuantisedM);
  EXPECT_NEAR(lastPose(dir.file("est.log"), "CART_POSE_FOOT_SMOOTHED").distance_m, run.smoothed_m.back(), kQuantisedM);
  EXPECT_NEAR(run.raw_m.back(), -0.0621, 0.0001);  // docs/real_data.md
  EXPECT_NEAR(run.filtered_m.back(), 0.0051, 0.0001);
}

TEST(ImportMarkers, AxesAndFeet) {
  // OpenSim's Y up, X forward is real_foot's roll of +90 deg.
  const Eigen::Matrix3d roll = Eigen::AngleAxisd(0.5 * kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_TRUE(import::axesToCart("y", "x").isApprox(roll, 1e-15));
  EXPECT_TRUE(import::axesToCart("z", "x").isIdentity(1e-15));
  EXPECT_NEAR(import::axesToCart("-z", "y").determinant(), 1.0, 1e-15);
  EXPECT_THROW(import::axesToCart("z", "-z"), ConfigError);
  EXPECT_THROW(import::axesToCart("up", "x"), ConfigError);
  // A file without a known foot set: refused with its labels.
  drivers::MarkerFile f;
  f.rate_hz = 100;
  f.labels = {"A", "B"};
  f.times_s = {0.0};
  f.frames_m = {{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)}};
  test::TempDir dir;
  LogWriter w(dir.file("x.log"));
  try {
    import::importMarkers(f, "c3d", w, {}, "x.c3d");
    FAIL() << "no foot markers, yet imported";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("(A, B)"), std::string::npos) << e.what();
  }
}

TEST(Import, UnknownLcmLogIsListed) {
  test::TempDir dir;
  {
    LogWriter w(dir.file("u.log"));
    std::vector<uint8_t> a(16, 0), b(12, 0);
    putBe64(a.data(), 0x1122334455667788ULL);
    putBe64(b.data(), 0x0102030405060708ULL);
    for (int i = 0; i < 4; ++i) w.write(1000 + i, "WEATHER", a);
    w.write(2000, "ARM", b);
    w.write(2001, "ARM", a);  // another type on the same channel
    w.close();
  }
  EXPECT_EQ(import::detectRobot(dir.file("u.log")), nullptr);
  const std::string s = import::listUnknownLog(dir.file("u.log"));
  EXPECT_NE(s.find("6 events on 2 channels"), std::string::npos) << s;
  EXPECT_NE(s.find("WEATHER 4 messages, fingerprint 1122334455667788"), std::string::npos) << s;
  EXPECT_NE(s.find("ARM 2 messages, fingerprint mixed"), std::string::npos) << s;
}

// mocart-eval on an open path against a reference without heading: the method's path is rotated about the start onto
// it, so a path that is right but for its unknown start heading scores zero, and the rotation is that heading.
TEST(EvalReference, HeadinglessReferenceIsAlignedAboutTheStart) {
  eval::SessionData d;
  d.path_kind = "file";
  const double heading = 30.0 * kPi / 180;
  for (int k = 0; k <= 20; ++k) {
    CartPose p;
    p.time_us = k * 1000000;
    p.method = Method::kOdom;
    p.x_m = k * 1.0;  // 1 m/s straight ahead, then the reference has it at 30 deg
    p.y_m = 0.1 * k * k / 20.0;
    p.distance_m = k;
    p.valid = true;
    d.poses[Method::kOdom].push_back(p);
    if (k % 2 == 0) {
      const Eigen::Vector2d r = Eigen::Rotation2Dd(heading) * Eigen::Vector2d(p.x_m, p.y_m);
      d.truth.push_back({p.time_us, r.x() + (k == 20 ? 0.3 : 0.0), r.y(), std::nan(""), 0.0 + k, 1.0});
    }
  }
  const eval::SessionResult res = eval::evaluate(d, {});
  ASSERT_EQ(res.methods.size(), 1u);
  const auto& m = res.methods[0];
  EXPECT_FALSE(res.truth_has_heading);
  EXPECT_NEAR(m.rotation_deg, 30.0, 0.5);      // the last point's 0.3 m error turns the fit a little
  EXPECT_NEAR(m.end_err_m.norm(), 0.3, 0.05);  // the reference's last point is 0.3 m off the path
  EXPECT_NEAR(m.rms_position_err_m, 0.3 / std::sqrt(11.0), 0.03);  // one point in 11 off by 0.3 m
  EXPECT_TRUE(std::isnan(m.heading_err_deg));
}
