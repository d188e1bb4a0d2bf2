// The drivers' shared pieces: the reconnect/backoff component (with a fake clock) and the byte helpers.
#include "mocart/core/bytes.hpp"
#include "mocart/drivers/reconnector.hpp"

#include <gtest/gtest.h>

#include <vector>

using namespace mocart;
using namespace mocart::drivers;

namespace {
struct FakeClock {
  int64_t t = 1000000;
  Reconnector::Clock fn() {
    return [this] { return t; };
  }
};
}  // namespace

TEST(Reconnector, BacksOffExponentiallyUpToTheCapAndResetsOnConnect) {
  FakeClock clk;
  Reconnector r({100000, 400000, 2.0}, clk.fn());
  EXPECT_EQ(r.state(), LinkState::kDisconnected);
  EXPECT_TRUE(r.due());
  EXPECT_EQ(r.statusState(), "opening");
  // Failures wait 0.1, 0.2, 0.4, 0.4 s (the cap).
  std::vector<int64_t> waits;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(r.due());
    r.attemptFailed("/dev/x: No such file or directory");
    EXPECT_EQ(r.state(), LinkState::kBackoff);
    waits.push_back(r.nextAttemptUtime() - clk.t);
    clk.t = r.nextAttemptUtime() - 1;
    EXPECT_FALSE(r.due());
    clk.t += 1;
  }
  EXPECT_EQ(waits, (std::vector<int64_t>{100000, 200000, 400000, 400000}));
  EXPECT_EQ(r.statusState(), "opening: /dev/x: No such file or directory");
  EXPECT_EQ(r.attempts(), 4);
  EXPECT_EQ(r.failures(), 4);
  EXPECT_EQ(r.reconnects(), 0);

  r.connected();
  EXPECT_EQ(r.state(), LinkState::kConnected);
  EXPECT_EQ(r.statusState(), "running");
  EXPECT_FALSE(r.due());
  EXPECT_EQ(r.connections(), 1);
  EXPECT_EQ(r.reconnects(), 0);

  // Lost: wait the initial 0.1 s again, then a failure 0.1 s, then 0.2 s.
  r.lost("/dev/x: the device went away");
  EXPECT_EQ(r.state(), LinkState::kBackoff);
  EXPECT_EQ(r.nextAttemptUtime() - clk.t, 100000);
  EXPECT_EQ(r.statusState(), "reconnecting: /dev/x: the device went away");
  clk.t = r.nextAttemptUtime();
  ASSERT_TRUE(r.due());
  r.attemptFailed("/dev/x: busy");
  EXPECT_EQ(r.nextAttemptUtime() - clk.t, 100000);
  clk.t = r.nextAttemptUtime();
  r.attemptFailed("/dev/x: busy");
  EXPECT_EQ(r.nextAttemptUtime() - clk.t, 200000);
  clk.t = r.nextAttemptUtime();
  r.connected();
  EXPECT_EQ(r.reconnects(), 1);
  EXPECT_EQ(r.lastError(), "/dev/x: busy");
  EXPECT_EQ(r.attempts(), 8);  // 4 + 2 failures, 2 connections
}

TEST(Reconnector, HandshakeBeforeRunning) {
  FakeClock clk;
  Reconnector r({200000, 5000000, 2.0}, clk.fn());
  r.connected(true);
  EXPECT_EQ(r.state(), LinkState::kHandshake);
  EXPECT_TRUE(r.isConnected());
  EXPECT_EQ(r.statusState(), "handshake");
  r.handshakeDone();
  EXPECT_EQ(r.state(), LinkState::kConnected);
  EXPECT_STREQ(linkStateName(r.state()), "connected");
  r.lost("the server went away");
  EXPECT_FALSE(r.isConnected());
  EXPECT_EQ(r.nextAttemptUtime() - clk.t, 200000);
  r.handshakeDone();  // not in a handshake: no effect
  EXPECT_EQ(r.state(), LinkState::kBackoff);
}

TEST(Bytes, BigAndLittleEndianRoundTrip) {
  uint8_t b[8];
  putBe32(b, 0x01020304u);
  EXPECT_EQ(b[0], 1);
  EXPECT_EQ(b[3], 4);
  EXPECT_EQ(be32(b), 0x01020304u);
  putLe32(b, 0x01020304u);
  EXPECT_EQ(b[0], 4);
  EXPECT_EQ(le32(b), 0x01020304u);
  putLe64(b, 0x0102030405060708ull);
  EXPECT_EQ(le64(b), 0x0102030405060708ull);
  EXPECT_EQ(b[0], 8);
  putLe16(b, 0xBEEF);
  EXPECT_EQ(le16(b), 0xBEEF);
  putBe16(b, 0xBEEF);
  EXPECT_EQ(be16(b), 0xBEEF);
  EXPECT_EQ(b[0], 0xBE);
  putBeFloat(b, 1.5f);
  EXPECT_EQ(beFloat(b), 1.5f);
  putLeFloat(b, -2.25f);
  EXPECT_EQ(leFloat(b), -2.25f);
  std::vector<uint8_t> v;
  appendLe16(v, 0x0102);
  EXPECT_EQ(v[0], 0x02);
  v.clear();
  appendLe32(v, 7);
  appendLeFloat(v, 0.5f);
  ASSERT_EQ(v.size(), 8u);
  EXPECT_EQ(le32(v.data()), 7u);
  EXPECT_EQ(leFloat(v.data() + 4), 0.5f);
}
