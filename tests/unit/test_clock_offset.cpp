// The clock agreement's math (core/clock_offset.hpp): NTP's on-wire formula and the minimum-rtt rule, with
// symmetric and asymmetric delays; and the process side: STATUS channel names, restart counting.
#include "mocart/channels.hpp"
#include "mocart/clock_ping.hpp"
#include "mocart/core/clock_offset.hpp"
#include "mocart/process.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>

using namespace mocart;

namespace {
/// An exchange with the requester's clock `skew` ahead of the reference's, outbound and return delays, and the
/// reference's turnaround, starting at reference time t.
ClockExchange exchange(int64_t t, int64_t skew, int64_t out, int64_t back, int64_t turnaround = 20) {
  ClockExchange e;
  e.t1 = t + skew;
  e.t2 = t + out;
  e.t3 = e.t2 + turnaround;
  e.t4 = e.t3 + back + skew;
  return e;
}
}  // namespace

TEST(ClockOffset, SymmetricDelaysGiveTheExactOffsetAndRtt) {
  constexpr int64_t kSkew = 5000, kDelay = 300, kTurn = 40;
  const ClockExchange e = exchange(1000000, kSkew, kDelay, kDelay, kTurn);
  EXPECT_EQ(e.theta(), -kSkew);
  EXPECT_EQ(e.rtt(), 2 * kDelay);
  MinRttClockOffset est;
  EXPECT_FALSE(est.valid());
  EXPECT_EQ(est.offsetUs(), 0);
  ASSERT_TRUE(est.add(e));
  EXPECT_EQ(est.offsetUs(), kSkew);  // this host minus the reference
  EXPECT_EQ(est.rttUs(), 2 * kDelay);
  EXPECT_EQ(est.samples(), 1);
}

TEST(ClockOffset, AsymmetricDelaysAreOffByHalfTheirDifferenceAndTheMinimumRttSampleWins) {
  constexpr int64_t kSkew = -2500;
  // One-way delays: 200 us each way at best; queueing adds up to 8 ms to one direction.
  const ClockExchange slow_out = exchange(0, kSkew, 200 + 8000, 200);
  EXPECT_EQ(-slow_out.theta() - kSkew, -4000);  // half the 8 ms asymmetry
  const ClockExchange slow_back = exchange(1000000, kSkew, 200, 200 + 6000);
  EXPECT_EQ(-slow_back.theta() - kSkew, 3000);
  const ClockExchange best = exchange(2000000, kSkew, 200, 260);  // 60 us of asymmetry: 30 us off
  MinRttClockOffset est(16);
  est.add(slow_out);
  est.add(best);
  est.add(slow_back);
  for (int i = 0; i < 5; ++i) est.add(exchange(3000000 + i * 1000000, kSkew, 200 + 3000 + i, 200));
  EXPECT_EQ(est.rttUs(), best.rtt());
  EXPECT_NEAR(static_cast<double>(est.offsetUs()), kSkew, 30.0 + 1.0);
  EXPECT_EQ(est.samples(), 8);
}

TEST(ClockOffset, TheWindowForgetsOldSamples) {
  constexpr size_t kWindow = 4;
  MinRttClockOffset est(kWindow);
  est.add(exchange(0, 1000, 100, 100));  // the best, but it leaves the window
  for (int i = 1; i <= static_cast<int>(kWindow); ++i) est.add(exchange(i * 1000000, 1200, 500, 500));
  EXPECT_EQ(est.offsetUs(), 1200);  // the clock moved: the new samples speak
  EXPECT_EQ(est.rttUs(), 1000);
}

TEST(ClockOffset, ImpossibleExchangesAreRejected) {
  MinRttClockOffset est;
  ClockExchange e = exchange(0, 0, 100, 100);
  e.t4 = e.t1 - 1;  // answered before asked
  EXPECT_FALSE(est.add(e));
  e = exchange(0, 0, 100, 100);
  e.t3 = e.t2 - 5;  // answered before received
  EXPECT_FALSE(est.add(e));
  e = exchange(0, 0, 100, 100, 5000);  // a turnaround longer than the round trip
  e.t4 = e.t1 + 1000;
  EXPECT_FALSE(est.add(e));
  EXPECT_EQ(est.rejected(), 3);
  EXPECT_FALSE(est.valid());
}

TEST(ClockOffset, ThePongCarriesTheRequestAndTheReferencesStamps) {
  clock_ping_t p;
  p.utime = 111, p.nonce = 7, p.process = "GYRO", p.host = "cart-a", p.pid = 12;
  const clock_pong_t a = answerPing(p, 222, 333, "cart-b", 34);
  EXPECT_EQ(a.ping_utime, 111);
  EXPECT_EQ(a.recv_utime, 222);
  EXPECT_EQ(a.utime, 333);
  EXPECT_EQ(a.nonce, 7);
  EXPECT_EQ(a.process, "GYRO");
  EXPECT_EQ(a.host, "cart-a");
  EXPECT_EQ(a.pid, 12);
  EXPECT_EQ(a.reference_host, "cart-b");
  EXPECT_EQ(a.reference_pid, 34);
}

TEST(StatusChannels, OnePerProcessMatchedByTheTablesPattern) {
  EXPECT_EQ(channels::statusChannel("estimator"), "STATUS_ESTIMATOR");
  EXPECT_EQ(channels::statusChannel("cart-b.gyro"), "STATUS_CART_B_GYRO");
  ::unsetenv("MOCART_PROCESS_NAME");
  EXPECT_EQ(processName("mocart-estimator"), "estimator");
  ::setenv("MOCART_PROCESS_NAME", "gyro2", 1);
  EXPECT_EQ(processName("mocart-gyro"), "gyro2");
  ::unsetenv("MOCART_PROCESS_NAME");
  for (const char* c : {"STATUS_ESTIMATOR", "STATUS_RECORD", "STATUS_CART_B_GYRO", "STATUS"}) {
    EXPECT_TRUE(channels::isStatusChannel(c)) << c;
    EXPECT_TRUE(channels::hasRole(c, channels::Role::kHealth)) << c;
  }
  for (const char* c : {"STATUS_", "STATUS_lower", "STATUS_A.B", "RECORDER_STATUS"}) {
    EXPECT_FALSE(channels::isStatusChannel(c)) << c;
  }
  // The health regex (a subscription to every process's STATUS and the clock exchange) matches them all.
  const std::regex health(channels::regexOf(channels::Role::kHealth));
  for (const char* c : {"STATUS_ESTIMATOR", "STATUS_CART_B_GYRO", "STATUS", "CLOCK_PING", "CLOCK_PONG"}) {
    EXPECT_TRUE(std::regex_match(c, health)) << c;
  }
  for (const char* c : {"STATUS_", "GYRO", "RECORDER_STATUS"}) EXPECT_FALSE(std::regex_match(c, health)) << c;
  EXPECT_TRUE(channels::hasRole(channels::kClockPing, channels::Role::kHealth));
  EXPECT_TRUE(channels::hasRole(channels::kClockPong, channels::Role::kHealth));
}

TEST(StatusChannels, StartsAreCountedInTheStateDirectory) {
  const std::string dir = std::filesystem::temp_directory_path() / ("mocart_starts_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  ::unsetenv("MOCART_STATE_DIR");
  EXPECT_EQ(countStart("estimator"), 0);  // without the variable: nothing counted, nothing written
  EXPECT_FALSE(std::filesystem::exists(dir + "/estimator.starts"));
  ::setenv("MOCART_STATE_DIR", dir.c_str(), 1);
  EXPECT_EQ(countStart("estimator"), 0);  // the first start
  EXPECT_EQ(countStart("estimator"), 1);  // restarted once
  EXPECT_EQ(countStart("estimator"), 2);
  EXPECT_EQ(countStart("gyro"), 0);  // each process its own count
  std::ifstream in(dir + "/estimator.starts");
  int64_t n = 0;
  in >> n;
  EXPECT_EQ(n, 3);
  {
    std::ofstream bad(dir + "/mocap.starts");
    bad << "garbage";
  }
  EXPECT_EQ(countStart("mocap"), 0);  // unreadable: counts as none
  ::unsetenv("MOCART_STATE_DIR");
  std::filesystem::remove_all(dir);
}

TEST(StatusChannels, AStartIsCountedOnceItsFirstStatusIsOut) {
  const std::string dir = std::filesystem::temp_directory_path() / ("mocart_first_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  ::setenv("MOCART_STATE_DIR", dir.c_str(), 1);
  ::unsetenv("MOCART_PROCESS_NAME");
  writeStarts("estimator", 2);
  {
    StatusReporter status(nullptr, "mocart-estimator");
    EXPECT_EQ(status.restarts(), 2);
    EXPECT_EQ(startsSoFar("estimator"), 2);  // not yet: nothing on the file system before the first STATUS
    status.tick(true);
    EXPECT_EQ(startsSoFar("estimator"), 3);
    status.tick(true);
    EXPECT_EQ(startsSoFar("estimator"), 3);  // once per start
  }
  ::unsetenv("MOCART_STATE_DIR");
  std::filesystem::remove_all(dir);
}
