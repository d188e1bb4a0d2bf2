// mocart-estimator's library (LiveEstimator) on a memq:// bus: it acknowledges each input with its channel and
// sequence number, publishes the estimator's outputs, and counts an undecodable message without throwing.
#include "test_tools_util.hpp"

#include "mocart/channels.hpp"
#include "mocart/checkpoint_file.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/estimator_live.hpp"
#include "mocart/seq.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <mocart/estimator_ack_t.hpp>

using namespace mocart;

namespace {
struct Listener {
  std::vector<estimator_ack_t> acks;
  std::map<std::string, int64_t> outputs;
  void onAck(const lcm::ReceiveBuffer* rb, const std::string&) {
    if (auto a = decode<estimator_ack_t>(rb->data, rb->data_size)) acks.push_back(*a);
  }
  void onOutput(const lcm::ReceiveBuffer*, const std::string& ch) { ++outputs[ch]; }
};
}  // namespace

TEST(ToolsEstimator, AcknowledgesEveryInputAndPublishesTheOutputs) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  LiveEstimator est(bus, loadSessionConfig("").estimator, /*ack=*/true);
  Listener l;
  bus.subscribe(channels::kEstimatorAck, &Listener::onAck, &l);
  bus.subscribe("CART_POSE_.*", &Listener::onOutput, &l);
  auto events = test::simulated("straight_20m", 2);
  std::vector<std::pair<std::string, int64_t>> sent;
  for (const auto& e : events) {
    if (!channels::isSensorChannel(e.channel)) continue;
    bus.publish(e.channel, e.bytes.data(), static_cast<unsigned>(e.bytes.size()));
    sent.emplace_back(e.channel, messageSeq(e.bytes.data(), e.bytes.size()));
    if (sent.size() == 500) break;
  }
  while (bus.handleTimeout(0) > 0) {}
  ASSERT_EQ(l.acks.size(), sent.size());
  for (size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(l.acks[i].channel, sent[i].first) << i;
    EXPECT_EQ(l.acks[i].seq, sent[i].second) << i;
    EXPECT_EQ(l.acks[i].handled, static_cast<int64_t>(i + 1)) << i;
  }
  EXPECT_EQ(est.status().in(), 500);
  EXPECT_GT(l.outputs[channels::kCartPoseOdom], 0);
  EXPECT_EQ(est.status().out(), est.node().published());
}

TEST(ToolsEstimator, AnUndecodableMessageIsCountedNotThrown) {
  lcm::LCM bus("memq://");
  LiveEstimator est(bus, loadSessionConfig("").estimator, /*ack=*/false);
  const std::vector<uint8_t> junk(40, 0x5a);
  bus.publish(channels::kGyro, junk.data(), static_cast<unsigned>(junk.size()));
  while (bus.handleTimeout(0) > 0) {}
  EXPECT_EQ(est.status().in(), 1);
  EXPECT_EQ(est.status().errors(), 1);
  EXPECT_EQ(est.node().decodeErrors(), 1);
}

namespace {
int64_t counter(const LiveEstimator& est, const std::string& name) {
  for (const auto& [k, v] : est.node().counters())
    if (k == name) return v;
  return -1;
}
}  // namespace

TEST(ToolsEstimator, WritesItsCheckpointEveryIntervalOfInputTimeAndClosesItAtAStop) {
  const std::string path = ::testing::TempDir() + "mocart_live_ckpt_test.ckpt";
  std::remove(path.c_str());
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  EstimatorConfig cfg = loadSessionConfig("").estimator;
  LiveEstimator est(bus, cfg, /*ack=*/false, path);
  constexpr int kInputs = 1500;  // about 5 s of input time at 300 messages/s
  int64_t first_us = -1, last_us = -1;
  int sent = 0;
  for (const auto& e : test::simulated("straight_20m", 2)) {
    if (!channels::isSensorChannel(e.channel)) continue;
    bus.publish(e.channel, e.bytes.data(), static_cast<unsigned>(e.bytes.size()));
    if (first_us < 0) first_us = e.utime;
    last_us = e.utime;
    if (++sent == kInputs) break;
  }
  while (bus.handleTimeout(0) > 0) {}
  // One checkpoint per checkpoint_interval_s of input time processed (the time order holds the newest 0.2 s back).
  const double span_s = usToSeconds(last_us - first_us);
  const int64_t expected = static_cast<int64_t>(span_s / cfg.checkpoint_interval_s);
  EXPECT_NEAR(static_cast<double>(counter(est, "checkpoints_written")), static_cast<double>(expected), 2.0);
  bool missing = false;
  std::string error;
  auto bytes = readCheckpointFile(path, &missing, &error);
  ASSERT_TRUE(bytes) << error;
  DecodedCheckpoint d = decodeCheckpoint(*bytes);
  ASSERT_TRUE(d.checkpoint) << d.error;
  EXPECT_FALSE(d.checkpoint->closed);
  ASSERT_TRUE(est.writeCheckpoint(/*closed=*/true));
  bytes = readCheckpointFile(path, &missing, &error);
  d = decodeCheckpoint(*bytes);
  ASSERT_TRUE(d.checkpoint) << d.error;
  EXPECT_TRUE(d.checkpoint->closed);
  EXPECT_EQ(counter(est, "checkpoint_errors"), 0);
  std::remove(path.c_str());
}

TEST(ToolsEstimator, ACorruptCheckpointIsCountedAndTheEstimatorStartsFresh) {
  const std::string path = ::testing::TempDir() + "mocart_live_ckpt_corrupt.ckpt";
  std::string error;
  ASSERT_TRUE(writeCheckpointFile(path, std::vector<uint8_t>(64, 0x42), &error)) << error;
  lcm::LCM bus("memq://");
  LiveEstimator est(bus, loadSessionConfig("").estimator, /*ack=*/false, path);
  EXPECT_EQ(counter(est, "checkpoint_errors"), 1);
  EXPECT_EQ(counter(est, "resumes"), 0);
  std::remove(path.c_str());
}
