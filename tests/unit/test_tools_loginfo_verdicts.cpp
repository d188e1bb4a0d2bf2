// mocart-loginfo's verdicts on synthetic sessions written through LogWriter: a clean session (with the normal end:
// drivers stop first, the estimator a moment later) is clean and exits 0; an estimator killed mid-session, one
// restarted, a sequence going back, a pause of one channel while the others keep coming, and a process's clock far
// from the reference's are each found, named and (but for the clock) make the exit code 1.
#include "test_tools_util.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/tools/loginfo.hpp"

#include <gtest/gtest.h>
#include <mocart/cart_pose_t.hpp>
#include <mocart/encoders_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/status_t.hpp>

#include <algorithm>
#include <tuple>

using namespace mocart;
namespace li = mocart::tools::loginfo;

namespace {
constexpr int64_t kT0 = 1700000000000000;    // the session's first event, us
constexpr int64_t kSensorPeriodUs = 10000;   // 100 Hz
constexpr int64_t kSensorsEndUs = 20000000;  // the drivers finish 20 s in
constexpr int64_t kEstimatorPid = 4242, kRestartedPid = 4343, kEncodersPid = 4141, kRecorderPid = 4040;

struct Event {
  int64_t t;
  std::string channel;
  std::vector<uint8_t> bytes;
};

status_t statusMsg(const std::string& process, int32_t pid, const std::string& state, int64_t restarts,
                   int64_t clock_offset_us, bool reference = false) {
  status_t m{};
  m.process = process;
  m.host = "cart";
  m.pid = pid;
  m.state = state;
  m.counter_names = {"restarts", "clock_offset_us", "clock_rtt_us", "clock_samples"};
  m.counter_values = {restarts, clock_offset_us, 150, reference ? 0 : 10};
  if (reference) {
    m.counter_names.push_back("clock_reference");
    m.counter_values.push_back(1);
  }
  m.num_counters = static_cast<int32_t>(m.counter_names.size());
  return m;
}

/// What can go wrong in the synthetic session.
struct Faults {
  int64_t estimator_dies_us = -1;       ///< kill -9 of the estimator then (-1: never)
  int64_t estimator_back_us = -1;       ///< restarted then (-1: not restarted)
  int64_t encoders_pause_from_us = -1;  ///< ENCODERS silent from..to (the encoder poses too)
  int64_t encoders_pause_to_us = -1;
  int64_t gyro_seq_back_at_us = -1;  ///< GYRO's numbering starts again at 0 there
  int64_t estimator_clock_us = 30;   ///< the estimator's clock offset in its STATUS
};

/// A 20 s session: ENCODERS and GYRO at 100 Hz from t = 0, a CART_POSE_ODOM per ENCODERS message while the
/// estimator runs, STATUS of the encoder driver, the estimator and the recorder at 1 Hz, the drivers finishing at
/// 20 s, the estimator stopping at 21 s and the recorder's last STATUS at 21.3 s.
std::vector<Event> session(const Faults& f) {
  std::vector<Event> ev;
  auto estimatorUp = [&](int64_t t) {
    if (f.estimator_dies_us >= 0 && t >= f.estimator_dies_us)
      return f.estimator_back_us >= 0 && t >= f.estimator_back_us;
    return true;
  };
  int64_t enc_seq = 0, gyro_seq = 0, pose_seq = 0;
  bool gyro_reset = false;
  for (int64_t t = 0; t < kSensorsEndUs; t += kSensorPeriodUs) {
    const bool paused = t >= f.encoders_pause_from_us && t < f.encoders_pause_to_us;
    if (!paused) {
      encoders_t e{};
      e.utime = kT0 + t;
      e.seq = enc_seq++;
      ev.push_back({t, channels::kEncoders, encode(e)});
      if (estimatorUp(t)) {
        cart_pose_t p{};
        p.utime = kT0 + t;
        p.seq = pose_seq++;
        ev.push_back({t + 300, channels::kCartPoseOdom, encode(p)});
      }
    }
    if (f.gyro_seq_back_at_us >= 0 && t >= f.gyro_seq_back_at_us && !gyro_reset) {
      gyro_reset = true;
      gyro_seq = 0;
    }
    gyro_t g{};  // the channel's own type: loginfo counts a message of another type as junk (it does not decode)
    g.utime = kT0 + t;
    g.seq = gyro_seq++;
    ev.push_back({t + 100, channels::kGyro, encode(g)});
  }
  for (int64_t t = 500000; t <= 21300000; t += 1000000) {
    if (t < kSensorsEndUs)
      ev.push_back({t, "STATUS_ENCODERS", encode(statusMsg("mocart-encoders", kEncodersPid, "running", 0, 10))});
    if (estimatorUp(t) && t < 21000000) {
      const bool second = f.estimator_back_us >= 0 && t >= f.estimator_back_us;
      ev.push_back({t + 1000, "STATUS_ESTIMATOR",
                    encode(statusMsg("mocart-estimator", second ? kRestartedPid : kEstimatorPid, "running",
                                     second ? 1 : 0, f.estimator_clock_us))});
    }
    ev.push_back({t + 2000, "STATUS_RECORD", encode(statusMsg("mocart-record", kRecorderPid, "running", 0, 0, true))});
  }
  ev.push_back(
      {kSensorsEndUs, "STATUS_ENCODERS", encode(statusMsg("mocart-encoders", kEncodersPid, "finished", 0, 10))});
  if (estimatorUp(21000000)) {
    const bool second = f.estimator_back_us >= 0;
    ev.push_back({21000000, "STATUS_ESTIMATOR",
                  encode(statusMsg("mocart-estimator", second ? kRestartedPid : kEstimatorPid, "stopping",
                                   second ? 1 : 0, f.estimator_clock_us))});
  }
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  return ev;
}

li::Report judge(const test::TempDir& dir, const Faults& f, const li::Options& o = {}) {
  const std::string path = dir.file("s.lcmlog");
  {
    LogWriter w(path);
    for (const Event& e : session(f)) w.write(kT0 + e.t, e.channel, e.bytes);
    w.close();
  }
  return li::summarize({path}, o);
}

bool has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }
}  // namespace

TEST(ToolsLoginfoVerdicts, ACleanSessionWithItsNormalEndIsClean) {
  test::TempDir dir;
  const li::Report r = judge(dir, {});
  const std::string text = li::render(r);
  EXPECT_TRUE(r.silences.empty()) << text;
  EXPECT_TRUE(r.restarts.empty()) << text;
  EXPECT_TRUE(r.crashes.empty()) << text;
  EXPECT_EQ(r.seq_back, 0);
  EXPECT_FALSE(r.faulty());
  EXPECT_EQ(li::exitCode(r), kExitOk);
  EXPECT_TRUE(has(text, "verdict: clean")) << text;
  // Every process's clock is listed; the recorder is the reference; none is warned about.
  ASSERT_EQ(r.clocks.size(), 3u) << text;
  EXPECT_TRUE(has(text, "estimator    mocart-estimator@cart pid 4242: +30 us (rtt 150 us, 10 samples)\n")) << text;
  EXPECT_TRUE(has(text, "record       mocart-record@cart pid 4040: the clock reference")) << text;
  EXPECT_FALSE(has(text, "WARNING")) << text;
}

TEST(ToolsLoginfoVerdicts, AnEstimatorKilledMidSessionIsSilentToTheEndAndCrashed) {
  test::TempDir dir;
  constexpr int64_t kDies = 12000000;
  Faults f;
  f.estimator_dies_us = kDies;
  const li::Report r = judge(dir, f);
  const std::string text = li::render(r);
  ASSERT_EQ(r.silences.size(), 1u) << text;
  const li::Silence& s = r.silences[0];
  EXPECT_EQ(s.channel, channels::kCartPoseOdom);
  EXPECT_TRUE(s.to_end);
  EXPECT_EQ(s.from_us, kT0 + kDies - kSensorPeriodUs + 300);  // its last pose
  EXPECT_TRUE(s.other == channels::kEncoders || s.other == channels::kGyro) << s.other;
  constexpr int64_t kSensorMessagesAfter = (kSensorsEndUs - kDies) / kSensorPeriodUs;  // 800
  EXPECT_NEAR(static_cast<double>(s.other_count), kSensorMessagesAfter, 2);
  EXPECT_NEAR(static_cast<double>(s.missing), kSensorMessagesAfter, 2);  // up to the others' last message
  EXPECT_TRUE(has(text, "SILENT: CART_POSE_ODOM silent from 12.0 s to the end of the log")) << text;
  ASSERT_EQ(r.crashes.size(), 1u) << text;
  EXPECT_EQ(r.crashes[0].name, "estimator");
  EXPECT_EQ(r.crashes[0].state, "running");
  EXPECT_TRUE(has(text, "CRASHED?: estimator (pid 4242): last STATUS at 11.5 s said running: crashed?")) << text;
  EXPECT_EQ(li::exitCode(r), kExitFailed);
}

TEST(ToolsLoginfoVerdicts, ARestartedEstimatorIsARestartAndAGapOfItsPoses) {
  test::TempDir dir;
  constexpr int64_t kDies = 12300000, kBack = 13400000;
  Faults f;
  f.estimator_dies_us = kDies;
  f.estimator_back_us = kBack;
  const li::Report r = judge(dir, f);
  const std::string text = li::render(r);
  ASSERT_EQ(r.restarts.size(), 1u) << text;
  const li::Restart& x = r.restarts[0];
  EXPECT_EQ(x.name, "estimator");
  EXPECT_EQ(x.pid_before, kEstimatorPid);
  EXPECT_EQ(x.pid_after, kRestartedPid);
  EXPECT_EQ(x.restarts, 1);
  EXPECT_EQ(x.at_us, kT0 + 13501000);  // its first STATUS after the restart
  EXPECT_TRUE(has(text, "RESTART: estimator restarted at t=13.5 s (pid 4242 -> 4343")) << text;
  // Its gap: the poses it did not make while it was down.
  EXPECT_EQ(x.gap_channel, channels::kCartPoseOdom);
  EXPECT_EQ(x.gap_to_us - x.gap_from_us, kBack - kDies + kSensorPeriodUs);
  EXPECT_EQ(x.gap_missing, (kBack - kDies) / kSensorPeriodUs);
  EXPECT_TRUE(has(text, "its CART_POSE_ODOM paused 12.3-13.4 s (1.110 s, about 110 messages missing)")) << text;
  ASSERT_EQ(r.silences.size(), 1u) << text;
  const li::Silence& s = r.silences[0];
  EXPECT_EQ(s.channel, channels::kCartPoseOdom);
  EXPECT_FALSE(s.to_end);
  EXPECT_NEAR(static_cast<double>(s.to_us - s.from_us) * 1e-6, 1.1, 0.02);
  EXPECT_NEAR(static_cast<double>(s.other_count), 110, 2);
  EXPECT_TRUE(has(text, "SILENT: CART_POSE_ODOM silent 12.3-13.4 s (1.1 s) while")) << text;
  constexpr int64_t kPosesNotMade = (kBack - kDies) / kSensorPeriodUs;  // 110 encoder messages without a pose
  EXPECT_EQ(s.missing, kPosesNotMade);
  EXPECT_TRUE(has(text, "about 110 of its messages missing")) << text;
  EXPECT_TRUE(r.crashes.empty()) << text;  // the restarted one stopped cleanly
  EXPECT_EQ(li::exitCode(r), kExitFailed);
}

TEST(ToolsLoginfoVerdicts, AChannelPausingWhileTheOthersKeepComingIsSilent) {
  test::TempDir dir;
  Faults f;
  f.encoders_pause_from_us = 5000000;
  f.encoders_pause_to_us = 5400000;  // 0.4 s: below the 0.5 s floor, not a silence
  EXPECT_TRUE(judge(dir, f).silences.empty());
  f.encoders_pause_to_us = 5700000;  // 0.7 s: a silence of ENCODERS and of its poses, while GYRO kept coming
  const li::Report r = judge(dir, f);
  const std::string text = li::render(r);
  ASSERT_EQ(r.silences.size(), 2u) << text;
  for (const li::Silence& s : r.silences) {
    EXPECT_EQ(s.other, channels::kGyro) << text;
    EXPECT_NEAR(static_cast<double>(s.other_count), 70, 2) << text;
  }
  EXPECT_TRUE(has(text, "SILENT: ENCODERS silent 5.0-5.7 s (0.7 s) while GYRO kept coming (")) << text;
  EXPECT_EQ(r.seq_gaps, 0);  // the driver numbered only what it sent: silence is the only sign
  EXPECT_EQ(li::exitCode(r), kExitFailed);
}

TEST(ToolsLoginfoVerdicts, ASequenceGoingBackIsReported) {
  test::TempDir dir;
  Faults f;
  f.gyro_seq_back_at_us = 8000000;
  const li::Report r = judge(dir, f);
  const std::string text = li::render(r);
  EXPECT_EQ(r.channels.at(channels::kGyro).seq_back, 1);
  EXPECT_EQ(r.seq_back, 1);
  EXPECT_TRUE(has(text, "SEQ BACK: GYRO: the sequence number went back 1 time(s)")) << text;
  EXPECT_EQ(li::exitCode(r), kExitFailed);
}

TEST(ToolsLoginfoVerdicts, AClockFarFromTheReferenceIsWarnedAboutAlone) {
  test::TempDir dir;
  constexpr int64_t kSkewUs = 5000;
  Faults f;
  f.estimator_clock_us = kSkewUs;
  const li::Report r = judge(dir, f);
  const std::string text = li::render(r);
  int warned = 0;
  for (const li::ClockOffset& c : r.clocks) {
    warned += c.warn;
    EXPECT_EQ(c.warn, c.name == "estimator") << c.name;
  }
  EXPECT_EQ(warned, 1);
  EXPECT_TRUE(has(text, "CLOCK WARNING: estimator's clock is +5000 us off the reference's (above 2000 us)")) << text;
  EXPECT_EQ(li::exitCode(r), kExitOk);  // a warning, not a loss
  li::Options wide;
  wide.clock_warn_us = 6000;
  for (const li::ClockOffset& c : judge(dir, f, wide).clocks) EXPECT_FALSE(c.warn) << c.name;
}

TEST(ToolsLoginfoVerdicts, AProcessWhosePingsWereNeverAnsweredHasAnUnknownOffset) {
  test::TempDir dir;
  const std::string path = dir.file("u.lcmlog");
  {
    LogWriter w(path);
    for (int i = 0; i < 3; ++i) {
      status_t m = statusMsg("mocart-gyro", kEncodersPid, i == 2 ? "finished" : "running", 0, 0);
      m.counter_values[3] = 0;  // clock_samples: no answer
      m.counter_names.push_back("clock_pings");
      m.counter_values.push_back(i + 1);
      m.num_counters = static_cast<int32_t>(m.counter_names.size());
      w.write(kT0 + i * 1000000, "STATUS_GYRO", encode(m));
    }
    w.close();
  }
  const li::Report r = li::summarize({path});
  ASSERT_EQ(r.clocks.size(), 1u);
  EXPECT_EQ(r.clocks[0].samples, 0);
  EXPECT_FALSE(r.clocks[0].warn);
  EXPECT_TRUE(has(li::render(r), "gyro         mocart-gyro@cart pid 4141: unknown (its pings were never answered"))
      << li::render(r);
}

TEST(ToolsLoginfoVerdicts, TwoProcessesOnOneStatusChannelAreAClashAndASamePidRestartIsFoundByItsStartTime) {
  test::TempDir dir;
  const std::string path = dir.file("c.lcmlog");
  constexpr int32_t kSamePid = 1;  // pid 1 in a container, every start
  {
    LogWriter w(path);
    for (int i = 0; i < 6; ++i) {
      const int64_t t = kT0 + i * 1000000;
      const std::string state = i == 5 ? "finished" : "running";
      // Two recorders, both "record": interleaved.
      w.write(t, "STATUS_RECORD", encode(statusMsg("mocart-record", 100, state, 0, 0, true)));
      w.write(t + 10, "STATUS_RECORD", encode(statusMsg("mocart-record", 200, state, 0, 0, true)));
      // A gyro driver restarted at 3 s with the same pid: a new start time and restarts 1.
      status_t g = statusMsg("mocart-gyro", kSamePid, state, i < 3 ? 0 : 1, 0);
      g.counter_names.push_back("started_utime");
      g.counter_values.push_back(i < 3 ? kT0 : kT0 + 2900000);
      g.num_counters = static_cast<int32_t>(g.counter_names.size());
      w.write(t + 20, "STATUS_GYRO", encode(g));
    }
    w.close();
  }
  const li::Report r = li::summarize({path});
  const std::string text = li::render(r);
  ASSERT_EQ(r.clashes.size(), 1u) << text;
  EXPECT_EQ(r.clashes[0].key, "STATUS_RECORD");
  EXPECT_TRUE(has(text, "NAME CLASH: record: processes 100 and 200 publish on STATUS_RECORD")) << text;
  ASSERT_EQ(r.restarts.size(), 1u) << text;
  EXPECT_EQ(r.restarts[0].name, "gyro");
  EXPECT_EQ(r.restarts[0].pid_before, kSamePid);
  EXPECT_EQ(r.restarts[0].pid_after, kSamePid);
  EXPECT_EQ(r.restarts[0].at_us, kT0 + 3000020);
  EXPECT_TRUE(r.crashes.empty()) << text;
}
