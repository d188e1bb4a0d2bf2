// Wrap-around of 32-bit counters and the passive minimum-latency clock mapping.
#include "mocart/core/clock_sync.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace mocart;

TEST(Unwrap32, SignedDifferencesAccumulateAcrossTheWrap) {
  Unwrap32 u;
  EXPECT_EQ(u.update(0xFFFFFFF0u), 0xFFFFFFF0LL);
  EXPECT_EQ(u.update(0x00000010u), 0xFFFFFFF0LL + 0x20);  // forward across the wrap
  EXPECT_EQ(u.update(0xFFFFFFF8u), 0xFFFFFFF0LL + 0x20 - 0x18);  // and back
}

TEST(PassiveClockMap, FollowsTheMinimumLatencyAndIgnoresSpikes) {
  std::mt19937 rng(3);
  std::exponential_distribution<double> lat(1.0 / 800.0);  // USB latency, mean 0.8 ms
  PassiveClockMap m(1e-4);
  const int64_t offset = 1700000000000000;  // host = device + offset
  int64_t worst = 0;
  for (int k = 0; k < 5000; ++k) {
    const int64_t dev = 1000000 + 10000LL * k;
    int64_t l = 300 + static_cast<int64_t>(lat(rng));  // at least 0.3 ms on the wire
    if (k % 500 == 250) l += 50000;                     // a 50 ms stall
    const int64_t mapped = m.update(dev, dev + offset + l);
    if (k > 100) worst = std::max(worst, std::abs(mapped - (dev + offset + 300)));
  }
  // After warm-up the mapped time is within 1 ms of the true instant plus the minimum latency.
  EXPECT_LT(worst, 1000);
}

TEST(PassiveClockMap, TracksADriftingDeviceClock) {
  PassiveClockMap m(2e-4);
  int64_t err = 0;
  for (int k = 0; k < 60000; ++k) {  // 10 min at 100 Hz, device clock 50 ppm slow
    const int64_t host_true = 10000LL * k;
    const int64_t dev = static_cast<int64_t>(static_cast<double>(host_true) * (1 - 50e-6));
    const int64_t mapped = m.update(dev, host_true + 400 + (k % 7) * 100);
    if (k > 1000) err = std::max(err, std::abs(mapped - host_true - 400));
  }
  EXPECT_LT(err, 700);
}
