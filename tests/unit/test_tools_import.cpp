// mocart-import: the foreign decoders on the committed Maebot log (tests/data/maebot2016, MIT) and on hostile bytes,
// and the MBot 2017 square (../shared/data, reference only: skipped when absent) imported and run through the
// estimator and the evaluation against OptiTrack.
#include "mocart/analysis/evaluation.hpp"
#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/bytes.hpp"
#include "mocart/io/import.hpp"
#include "mocart/tools/eval_session.hpp"
#include "mocart/tools/offline.hpp"
#include "test_config_util.hpp"
#include "test_tools_util.hpp"

#include <mocart/cart_pose_t.hpp>
#include <mocart/encoders_t.hpp>
#include <mocart/ground_truth_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/session_info_t.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

using namespace mocart;
using namespace mocart::tools;

namespace {

const std::string kMaebotLog = MOCART_TEST_DATA "/maebot2016/convex_tsnowak.log";
constexpr double kPi = 3.14159265358979323846;

std::vector<uint8_t> withHash(uint64_t hash, size_t payload) {
  std::vector<uint8_t> b(8 + payload, 0);
  putBe64(b.data(), hash);
  return b;
}

}  // namespace

TEST(ImportDecoders, MaebotLogFirstMessages) {
  const auto events = test::readLog(kMaebotLog);
  std::optional<import::ForeignEncoders> enc;
  std::optional<import::ForeignGyro> gyro;
  for (const auto& ev : events) {
    if (!enc && ev.channel == "MAEBOT_ENCODERS") enc = import::decodeMaebotEncoders(ev.data);
    if (!gyro && ev.channel == "MAEBOT_IMU") gyro = import::decodeMaebotImu(ev.data);
  }
  ASSERT_TRUE(enc && gyro);
  EXPECT_EQ(enc->utime, 1447367745684375);
  EXPECT_EQ(enc->left, 344092);
  EXPECT_EQ(enc->right, 475427);
  // raw_angular_velocity[2] = 102 counts at 131 LSB per deg/s.
  EXPECT_NEAR(gyro->yaw_rate_radps, 102.0 / 131.0 * kPi / 180.0, 1e-12);
  EXPECT_EQ(gyro->utime, 7363956200);  // the firmware's constant utime
}

TEST(ImportDecoders, RejectWrongFingerprintLengthAndNaN) {
  std::string why;
  auto b = withHash(import::kMbotEncoderHash, 28);  // 8 + 8 + 8 + 2 + 2
  EXPECT_TRUE(import::decodeMbotEncoders(b));
  b.push_back(0);  // a trailing byte
  EXPECT_FALSE(import::decodeMbotEncoders(b, &why));
  EXPECT_NE(why.find("37 bytes, the type has 36"), std::string::npos) << why;
  b.resize(20);  // truncated
  EXPECT_FALSE(import::decodeMbotEncoders(b, &why));
  EXPECT_FALSE(import::decodeMbotEncoders({1, 2, 3}, &why));
  EXPECT_NE(why.find("shorter than a fingerprint"), std::string::npos) << why;
  // Another type's bytes of the right length: the fingerprint tells.
  EXPECT_FALSE(import::decodeMbotImu(withHash(import::kPoseXytHash, 60), &why));
  EXPECT_NE(why.find("fingerprint 1f317af1246276ac"), std::string::npos) << why;
  // pose_xyt_t with a NaN theta.
  auto p = withHash(import::kPoseXytHash, 20);
  putBeFloat(p.data() + 8 + 16, std::nanf(""));
  EXPECT_FALSE(import::decodePoseXyt(p, &why));
  EXPECT_NE(why.find("not finite"), std::string::npos) << why;
  // MBot gyro[2] = 90 deg/s decodes to pi/2 rad/s.
  auto g = withHash(import::kMbotImuHash, 60);
  putBeFloat(g.data() + 8 + 8 + 8, 90.0f);
  const auto gy = import::decodeMbotImu(g);
  ASSERT_TRUE(gy);
  EXPECT_NEAR(gy->yaw_rate_radps, kPi / 2, 1e-6);
  EXPECT_FALSE(import::decodeMaebotImu(withHash(import::kMaebotImuHash, 79)));
  EXPECT_FALSE(import::decodeMaebotEncoders(withHash(import::kMaebotEncodersHash, 15)));
}

TEST(Import, MaebotSessionCountsStampsAndHeading) {
  test::TempDir dir;
  const import::Robot* robot = import::detectRobot(kMaebotLog);
  ASSERT_EQ(robot, &import::maebot2016());
  LogReader r(kMaebotLog);
  LogWriter w(dir.file("mae.log"));
  const auto st = import::run(r, w, *robot, {});
  EXPECT_EQ(st.written.at(channels::kEncoders), 3422);
  EXPECT_EQ(st.written.at(channels::kGyro), 1376);
  EXPECT_EQ(st.written.count(channels::kGroundTruth), 0u);  // SLAM_POSE is a reference, not truth: not imported
  EXPECT_EQ(st.skipped.at("SLAM_POSE"), 457);
  EXPECT_EQ(st.skipped.at("RPLIDAR_LASER"), 459);
  EXPECT_TRUE(st.undecodable.empty());
  EXPECT_EQ(st.clock_rejected, 0);
  EXPECT_EQ(st.stamps_held, 1);  // one IMU receive time at or before the previous one

  // The encoder stamps are the robot clock mapped onto the log's: never after the receive time, and the encoder-only
  // heading change with the nominal geometry is MANIFEST's +921.8 deg.
  const WheelGeometry& g = robot->geometry;
  std::optional<encoders_t> first, last;
  int64_t prev_gyro = 0, n_gyro = 0;
  for (const auto& ev : test::readLog(dir.file("mae.log"))) {
    if (ev.channel == channels::kEncoders) {
      const auto m = decode<encoders_t>(ev.data.data(), ev.data.size());
      ASSERT_TRUE(m);
      EXPECT_LE(m->utime, m->recv_utime);
      if (!first) first = m;
      last = m;
    } else if (ev.channel == channels::kGyro) {
      const auto m = decode<gyro_t>(ev.data.data(), ev.data.size());
      ASSERT_TRUE(m);
      // No usable device clock: the receive time, or 1 us after the previous stamp where the log's receive times
      // step back.
      EXPECT_EQ(m->utime, std::max(m->recv_utime, prev_gyro + 1));
      EXPECT_EQ(m->device_utime, 0);
      EXPECT_GT(m->utime, prev_gyro);
      prev_gyro = m->utime;
      ++n_gyro;
    }
  }
  ASSERT_TRUE(first && last);
  EXPECT_EQ(n_gyro, 1376);
  const double per_tick = kPi * g.left_diameter_m / g.counts_per_rev;
  EXPECT_NEAR(per_tick, 0.100528 / 1200, 1e-12);
  const double heading_deg =
      static_cast<double>((last->right_count - first->right_count) - (last->left_count - first->left_count)) *
      per_tick / g.separation_m * 180 / kPi;
  EXPECT_NEAR(heading_deg, 921.8, 0.1);  // MANIFEST's independent figure, given to 0.1 deg (this code: 921.75 deg)

  // Through the estimator with the importer's session file: wheel odometry turns exactly the encoders' heading; the
  // gyro method (bias from the first standstill) 932.36 deg, MANIFEST's bias-removed gyro z being 933.5 deg. The
  // committed log and the code fix both figures (no seed, no run-to-run spread): the gyro's is asserted to 0.02 deg,
  // 2 % of its 1.14 deg difference from MANIFEST's integration, so a bias estimate a few per cent off fails (the
  // former 0.2 deg let an 18 % change of that difference through).
  std::ofstream(dir.file("mae.yaml")) << import::sessionYaml(*robot, kMaebotLog);
  {
    LogReader in(dir.file("mae.log"));
    LogWriter est(dir.file("est.log"));
    const auto off = offline::run(in, est, loadSessionConfig(dir.file("mae.yaml")).estimator, {});
    EXPECT_EQ(off.handled, 3422 + 1376);
  }
  std::map<std::string, double> yaw_deg;
  for (const auto& ev : test::readLog(dir.file("est.log"))) {
    if (ev.channel != channels::kCartPoseOdom && ev.channel != channels::kCartPoseGyro) continue;
    const auto p = decode<cart_pose_t>(ev.data.data(), ev.data.size());
    ASSERT_TRUE(p);
    yaw_deg[ev.channel] = p->yaw_rad * 180 / kPi;
  }
  EXPECT_NEAR(yaw_deg[channels::kCartPoseOdom], heading_deg, 0.01);
  EXPECT_NEAR(yaw_deg[channels::kCartPoseGyro], 932.363, 0.02);
}

TEST(Import, SessionYamlLoadsWithTheRobotsGeometry) {
  test::TempDir dir;
  std::ofstream(dir.file("s.yaml")) << import::sessionYaml(import::mbot2017(), "x.log");
  const SessionConfig cfg = loadSessionConfig(dir.file("s.yaml"));
  const WheelGeometry& g = cfg.estimator.wheels;
  EXPECT_NEAR(kPi * g.left_diameter_m / g.counts_per_rev, 1.540e-4, 1e-12);  // m per tick
  EXPECT_NEAR(g.separation_m, 0.210, 1e-12);
  EXPECT_TRUE(cfg.estimator.expected[static_cast<size_t>(Stream::kEncoders)]);
  EXPECT_TRUE(cfg.estimator.expected[static_cast<size_t>(Stream::kGyro)]);
  EXPECT_FALSE(cfg.estimator.expected[static_cast<size_t>(Stream::kMocap)]);  // no mocap on a robot
  // Every written key loads back as the robot's figures, to the last digit.
  for (const import::Robot* robot : {&import::mbot2017(), &import::maebot2016()}) {
    SessionConfig expected;
    expected.estimator.wheels = robot->geometry;
    expected.estimator.expected = {true, true, false};  // gyro, encoders
    size_t keys = 0;
    EXPECT_EQ(test::writtenKeysDiffer(import::sessionYaml(*robot, "x.log"), dir.file("r.yaml"), expected, &keys), "");
    EXPECT_EQ(keys, 5u);
  }
}

// The MBot 2017 square (reference only: read in place from ../shared/data, skipped when absent) imported, run
// through the estimator with the session file the importer wrote, and scored against OptiTrack by mocart-eval's
// evaluation. Expected: every sensor message imported and processed; the end errors measured with this importer
// (docs/real_data.md), within stated tolerances; MANIFEST's independent figures are 3.4 % / 9 deg (wheel odometry)
// and 2.5 % / 2 deg (gyro).
TEST(Import, MbotSquareAgainstOptiTrack) {
  const std::string dir = test::sharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "no shared data folder ($MOCART_SHARED_DATA or ../shared/data): reference-only data";
  const std::string in = dir + "/mbot2017/sweep_drive_square_10mx10m_5cm.log";
  ASSERT_TRUE(std::filesystem::exists(in)) << "the shared data folder " << dir << " has no " << in;
  test::TempDir tmp;
  const import::Robot* robot = import::detectRobot(in);
  ASSERT_EQ(robot, &import::mbot2017());
  {
    LogReader r(in);
    LogWriter w(tmp.file("mbot.log"));
    const auto st = import::run(r, w, *robot, {});
    EXPECT_EQ(st.written.at(channels::kEncoders), 620);
    EXPECT_EQ(st.written.at(channels::kGyro), 620);
    EXPECT_EQ(st.written.at(channels::kGroundTruth), 2428);
    EXPECT_EQ(st.skipped.at("ODOMETRY"), 1240);
    EXPECT_EQ(st.skipped.at("SLAM_POSE"), 118);
    EXPECT_TRUE(st.undecodable.empty());
    EXPECT_EQ(st.clock_rejected, 0);             // the link's 1.6 s stalls are within the import's 5 s tolerance
    EXPECT_NEAR(st.truth_length_m, 4.30, 0.01);  // MANIFEST: 4.30 m of path, 263 deg of turning, gap 3 cm
    EXPECT_NEAR(st.truth_turn_deg, 262.7, 0.5);
    EXPECT_NEAR(st.truth_gap_m, 0.034, 0.002);
  }
  std::ofstream(tmp.file("mbot.yaml")) << import::sessionYaml(*robot, in);
  const SessionConfig cfg = loadSessionConfig(tmp.file("mbot.yaml"));
  {
    LogReader r(tmp.file("mbot.log"));
    LogWriter w(tmp.file("est.log"));
    const auto st = offline::run(r, w, cfg.estimator, {});
    EXPECT_EQ(st.handled, 1240);
    EXPECT_EQ(st.decode_errors, 0);
  }
  const eval::SessionData d = eval::readSession(tmp.file("est.log"));
  EXPECT_TRUE(d.closed);
  EXPECT_EQ(d.direction, -1);  // counter-clockwise (the heading rises by 263 deg)
  const eval::SessionResult res = eval::evaluate(d, {});
  ASSERT_EQ(res.kind, "closed");
  std::map<Method, eval::MethodResult> by;
  for (const auto& m : res.methods) by[m.method] = m;
  ASSERT_TRUE(by[Method::kOdom].valid && by[Method::kGyro].valid);
  EXPECT_NEAR(by[Method::kOdom].return_err_pct, 3.39, 0.1);
  EXPECT_NEAR(by[Method::kOdom].heading_err_deg, 9.06, 0.3);
  EXPECT_NEAR(by[Method::kGyro].return_err_pct, 2.39, 0.1);
  EXPECT_NEAR(by[Method::kGyro].heading_err_deg, 1.49, 0.3);
}
