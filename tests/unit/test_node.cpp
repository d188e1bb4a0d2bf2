// The conversion layer and the estimator node: bytes in, bytes out; bad bytes are counted, not fatal.
// One test runs the node behind a real in-process LCM bus (memq://).
#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/sim_events.hpp"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <map>

using namespace mocart;

TEST(Convert, SensorMessagesRoundTrip) {
  EncoderSample e;
  e.time_us = 123;
  e.seq = 4;
  e.left_count = -5000000000LL;
  e.right_count = 7;
  const auto m = decode<encoders_t>(encode(toLcm(e)).data(), encode(toLcm(e)).size());
  ASSERT_TRUE(m);
  const EncoderSample back = fromLcm(*m);
  EXPECT_EQ(back.left_count, e.left_count);
  EXPECT_EQ(back.right_count, 7);
  EXPECT_EQ(back.seq, 4);
  EXPECT_EQ(m->utime, 123);
}

TEST(Convert, WrongTypeOrShortBytesDoNotDecode) {
  const auto bytes = encode(toLcm(EncoderSample{}));
  EXPECT_FALSE(decode<gyro_t>(bytes.data(), bytes.size()));
  EXPECT_FALSE(decode<encoders_t>(bytes.data(), bytes.size() - 3));
}

TEST(EstimatorNode, UndecodableMessagesAreCountedAndOthersIgnored) {
  int published = 0;
  EstimatorNode node(EstimatorConfig{}, [&](const std::string&, const std::vector<uint8_t>&, int64_t) { ++published; });
  const uint8_t junk[5] = {1, 2, 3, 4, 5};
  EXPECT_FALSE(node.handle(channels::kGyro, junk, sizeof junk));
  EXPECT_TRUE(node.handle("SOMETHING_ELSE", junk, sizeof junk));
  EXPECT_EQ(node.decodeErrors(), 1);
  EXPECT_EQ(node.handled(), 1);
  EXPECT_EQ(published, 0);
}

TEST(EstimatorNode, RunsBehindAnInProcessLcmBus) {
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  std::map<std::string, int> out;
  EstimatorNode node(EstimatorConfig{}, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
    bus.publish(ch, b.data(), static_cast<unsigned>(b.size()));
  });
  struct Sink {
    EstimatorNode* node;
    std::map<std::string, int>* out;
    void onSensor(const lcm::ReceiveBuffer* rb, const std::string& ch) { node->handle(ch, rb->data, rb->data_size); }
    void onOutput(const lcm::ReceiveBuffer*, const std::string& ch) { ++(*out)[ch]; }
  } sink{&node, &out};
  for (const char* ch : {channels::kEncoders, channels::kGyro, channels::kMocapPoints, channels::kMocapLayout})
    bus.subscribe(ch, &Sink::onSensor, &sink)->setQueueCapacity(0);
  bus.subscribe("CART_POSE_.*|MARKERS_WORLD_.*", &Sink::onOutput, &sink)->setQueueCapacity(0);

  sim::ScenarioConfig cfg = sim::namedScenario("straight_20m");
  cfg.motion.still_start_s = 1.5;
  sim::Scenario sc(cfg, 1, 0);
  int sent = 0;
  for (const auto& e : simEvents(sc, kSimEncoders | kSimGyro | kSimMocap, 1.0)) {
    if (e.utime > 3000000) break;
    bus.publish(e.channel, e.bytes.data(), static_cast<unsigned>(e.bytes.size()));
    ++sent;
    while (bus.handleTimeout(0) > 0) {}
  }
  node.flush();
  while (bus.handleTimeout(0) > 0) {}
  // 3 s at 100 Hz: 301 encoder samples, 300 gyro samples, 301 mocap frames and their layout at 0, 1, 2 and 3 s; one
  // pose per encoder sample for odometry and gyro, one per frame for the two foot methods and MARKERS_WORLD_POINTS,
  // whose layout goes out as often as the frames'.
  EXPECT_EQ(sent, 902 + 4);
  EXPECT_EQ(out[poseChannel(Method::kOdom)], 301);
  EXPECT_EQ(out[poseChannel(Method::kGyro)], 301);
  EXPECT_EQ(out[poseChannel(Method::kFoot)], 301);
  EXPECT_EQ(out[poseChannel(Method::kFootRaw)], 301);
  EXPECT_EQ(out[channels::kMarkersWorldPoints], 301);
  EXPECT_EQ(out[channels::kMarkersWorldLayout], 4);
}
