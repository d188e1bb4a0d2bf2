// mocart-playback's library: the plan (channel filter, time window), pacing, which acknowledgement lockstep waits
// for, and a lockstep run over memq:// against the live estimator (mocart-estimator's library) and against a
// responder that acknowledges the wrong sequence numbers.
#include "test_tools_util.hpp"

#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/estimator_live.hpp"
#include "mocart/seq.hpp"
#include "mocart/tools/playback.hpp"

#include <gtest/gtest.h>
#include <mocart/estimator_ack_t.hpp>

using namespace mocart;
namespace pb = mocart::tools::playback;

namespace {
LogEvent event(int64_t t_us, const std::string& ch, std::vector<uint8_t> data = {}) {
  LogEvent ev;
  ev.timestamp_us = t_us;
  ev.channel = ch;
  ev.data = std::move(data);
  return ev;
}
std::vector<uint8_t> ackBytes(const std::string& ch, int64_t seq) {
  estimator_ack_t a;
  a.utime = 0;
  a.channel = ch;
  a.seq = seq;
  a.handled = 0;
  std::vector<uint8_t> b(static_cast<size_t>(a.getEncodedSize()));
  a.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}
/// The first n events of a simulated session, in a log.
std::string shortLog(const test::TempDir& dir, size_t n) {
  auto events = test::simulated("straight_20m", 2);
  events.resize(n);
  test::writeLog(dir.file("short.lcmlog"), events);
  return dir.file("short.lcmlog");
}
int64_t sensorMessages(const std::string& log) {
  int64_t n = 0;
  for (const auto& e : test::readLog(log)) n += channels::isSensorChannel(e.channel) ? 1 : 0;
  return n;
}
}  // namespace

TEST(ToolsPlayback, PlanAppliesTheChannelFilterAndTheTimeWindow) {
  pb::Options o;
  o.channels = "GYRO|MOCAP";
  o.exclude = "MOCAP";
  o.start_s = 1.0;
  o.end_s = 2.0;
  pb::Plan plan(o);
  using S = pb::Plan::Step;
  EXPECT_EQ(plan.step(event(10'000'000, "GYRO")), S::kBeforeStart);  // the log's first event: t = 0
  EXPECT_EQ(plan.step(event(10'999'999, "GYRO")), S::kBeforeStart);
  EXPECT_EQ(plan.step(event(11'000'000, "GYRO")), S::kPublish);
  EXPECT_EQ(plan.step(event(11'500'000, "MOCAP")), S::kFiltered);
  EXPECT_EQ(plan.step(event(11'500'000, "ENCODERS")), S::kFiltered);
  EXPECT_EQ(plan.step(event(12'000'000, "GYRO")), S::kPublish);
  EXPECT_EQ(plan.step(event(12'000'001, "GYRO")), S::kStop);
}

TEST(ToolsPlayback, LockstepExcludesTheEstimatorsChannelsFromTheRegistry) {
  pb::Options o;
  o.lockstep = true;
  pb::Plan plan(o);
  EXPECT_EQ(plan.exclude(), channels::regexOf(channels::Role::kEstimate));
  for (const auto& c : channels::all()) {
    const auto s = plan.step(event(0, c.name));
    EXPECT_EQ(s == pb::Plan::Step::kFiltered, c.role == channels::Role::kEstimate) << c.name;
  }
  o.exclude = "GYRO";  // an explicit exclusion replaces the default
  EXPECT_EQ(pb::Plan(o).step(event(0, channels::kCartPoseOdom)), pb::Plan::Step::kPublish);
}

TEST(ToolsPlayback, ABadRegexIsAConfigError) {
  pb::Options o;
  o.exclude = "[";
  EXPECT_THROW(pb::Plan{o}, ConfigError);
}

TEST(ToolsPlayback, PacerKeepsTheLogsSpacingDividedBySpeed) {
  pb::Pacer p(2.0, false);
  constexpr int64_t kNow = 5'000'000;
  EXPECT_EQ(p.due(1'000, kNow), kNow);                       // the first event at once
  EXPECT_EQ(p.due(1'000 + 2'000'000, 0), kNow + 1'000'000);  // 2 s of log at speed 2: 1 s later
  EXPECT_EQ(p.due(1'000 + 3, 0), kNow + 2);                  // rounded to the nearest us
  pb::Pacer fast(1.0, true);
  EXPECT_FALSE(fast.due(1'000, kNow).has_value());
}

TEST(ToolsPlayback, AckWaiterWaitsForTheSensorMessagesChannelAndSequenceNumber) {
  const auto events = test::simulated("straight_20m", 2);
  const SimEvent* gyro = nullptr;
  for (const auto& e : events) {
    if (e.channel == channels::kGyro && messageSeq(e.bytes.data(), e.bytes.size()) == 5) gyro = &e;
  }
  ASSERT_NE(gyro, nullptr);
  pb::AckWaiter w;
  EXPECT_FALSE(w.expect(event(0, channels::kGroundTruth, events.front().bytes)));  // not an estimator input
  ASSERT_TRUE(w.expect(event(0, gyro->channel, gyro->bytes)));
  EXPECT_EQ(w.seq(), 5);
  EXPECT_FALSE(w.satisfied());
  auto wrong_seq = ackBytes(channels::kGyro, 4), wrong_channel = ackBytes(channels::kMocap, 5);
  w.onAck(wrong_seq.data(), wrong_seq.size());
  w.onAck(wrong_channel.data(), wrong_channel.size());
  EXPECT_FALSE(w.satisfied());
  const std::vector<uint8_t> junk(30, 0xab);
  w.onAck(junk.data(), junk.size());
  EXPECT_EQ(w.bad(), 1);
  const auto right = ackBytes(channels::kGyro, 5);
  w.onAck(right.data(), right.size());
  EXPECT_TRUE(w.satisfied());
  EXPECT_EQ(w.undecodable(), 0);
  // The estimator's answer to a message it could not decode: the channel with seq -1.
  ASSERT_TRUE(w.expect(event(0, gyro->channel, gyro->bytes)));
  const auto undecodable = ackBytes(channels::kGyro, -1);
  w.onAck(undecodable.data(), undecodable.size());
  EXPECT_TRUE(w.satisfied());
  EXPECT_EQ(w.undecodable(), 1);
}

TEST(ToolsPlayback, LockstepGoesOnPastAMessageTheEstimatorCannotDecode) {
  // A GYRO message with a valid fingerprint and sequence number but a body cut short: the estimator cannot decode
  // it and answers seq -1; playback goes on at once instead of waiting out the timeout.
  test::TempDir dir;
  auto events = test::simulated("straight_20m", 2);
  events.resize(100);
  for (auto& e : events) {
    if (e.channel == channels::kGyro && messageSeq(e.bytes.data(), e.bytes.size()) == 3) e.bytes.resize(24);
  }
  test::writeLog(dir.file("cut.lcmlog"), events);
  lcm::LCM bus("memq://");
  LiveEstimator est(bus, loadSessionConfig("").estimator, /*ack=*/true);
  pb::Options o;
  o.fast = true;
  o.lockstep = true;
  o.ack_timeout_s = 5.0;
  LogReader reader(dir.file("cut.lcmlog"));
  pb::Plan plan(o);
  const auto t0 = nowUtime();
  const pb::Stats st = pb::run(bus, reader, plan, o);
  EXPECT_EQ(st.ack_timeouts, 0);
  EXPECT_EQ(st.undecodable, 1);
  EXPECT_EQ(est.node().decodeErrors(), 1);
  EXPECT_LT(nowUtime() - t0, 1'000'000);  // no 5 s wait
}

TEST(ToolsPlayback, LockstepAgainstTheLiveEstimatorNeverTimesOut) {
  test::TempDir dir;
  const std::string log = shortLog(dir, 400);
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  LiveEstimator est(bus, loadSessionConfig("").estimator, /*ack=*/true);
  pb::Options o;
  o.fast = true;
  o.lockstep = true;
  LogReader reader(log);
  pb::Plan plan(o);
  const pb::Stats st = pb::run(bus, reader, plan, o);
  EXPECT_EQ(st.ack_timeouts, 0);
  EXPECT_EQ(st.bad_acks, 0);
  EXPECT_EQ(st.published, 400);
  EXPECT_EQ(est.node().handled(), sensorMessages(log));
  EXPECT_EQ(est.status().errors(), 0);
}

TEST(ToolsPlayback, LockstepCountsAcknowledgementsOfTheWrongSequenceNumber) {
  test::TempDir dir;
  const std::string log = shortLog(dir, 60);
  lcm::LCM bus("memq://");
  struct Responder {  // acknowledges every sensor message with seq + 1
    lcm::LCM* bus;
    void on(const lcm::ReceiveBuffer* rb, const std::string& ch) {
      const auto b = ackBytes(ch, messageSeq(static_cast<const uint8_t*>(rb->data), rb->data_size) + 1);
      bus->publish(channels::kEstimatorAck, b.data(), static_cast<unsigned>(b.size()));
    }
  } responder{&bus};
  bus.subscribe(channels::regexOf(channels::Role::kSensor), &Responder::on, &responder);
  pb::Options o;
  o.fast = true;
  o.lockstep = true;
  o.ack_timeout_s = 0.005;
  LogReader reader(log);
  pb::Plan plan(o);
  const pb::Stats st = pb::run(bus, reader, plan, o);
  EXPECT_EQ(st.published, 60);
  EXPECT_EQ(st.ack_timeouts, sensorMessages(log));
  EXPECT_GT(st.ack_timeouts, 0);
}
