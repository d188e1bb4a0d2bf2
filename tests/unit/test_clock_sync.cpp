// Wrap-around of 32-bit counters and the passive minimum-latency clock mapping.
#include "mocart/core/clock_sync.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace mocart;

TEST(Unwrap32, SignedDifferencesAccumulateAcrossTheWrap) {
  Unwrap32 u;
  EXPECT_EQ(u.update(0xFFFFFFF0u), 0xFFFFFFF0LL);
  EXPECT_EQ(u.update(0x00000010u), 0xFFFFFFF0LL + 0x20);         // forward across the wrap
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
    if (k % 500 == 250) l += 50000;                    // a 50 ms stall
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

// A 1 kHz device clock seen through a latency of 300 us + exponential jitter: the truth the tests compare with.
namespace {
struct Stream {
  std::mt19937 rng{11};
  std::exponential_distribution<double> lat{1.0 / 500.0};
  int64_t offset = 1700000000000000;  // host = device + offset
  int64_t recv(int64_t dev) { return dev + offset + 300 + static_cast<int64_t>(lat(rng)); }
};
}  // namespace

TEST(PassiveClockMap, AWildDeviceTimeIsRejectedAndCountedAndTheStreamStaysOnTruth) {
  // A finding of fuzzing: one QTM frame with timestamp 2^40 us shifted every later stamp by -1.1e12 us.
  PassiveClockMap m(1e-4);
  Stream s;
  int64_t worst = 0;
  for (int k = 0; k < 3000; ++k) {
    const int64_t dev = 5000000 + 1000LL * k;
    if (k == 1500) {
      const int64_t wild = int64_t(1) << 40;
      const int64_t recv = s.recv(dev);
      EXPECT_EQ(m.observe(wild, recv), ClockObservation::kRejected);
      EXPECT_EQ(m.update(wild, recv), recv);  // stamped with its receive time
      continue;
    }
    const int64_t mapped = m.update(dev, s.recv(dev));
    if (k > 200) worst = std::max(worst, std::abs(mapped - (dev + s.offset + 300)));
  }
  EXPECT_EQ(m.rejected(), 2);
  EXPECT_EQ(m.resyncs(), 0);
  EXPECT_LT(worst, 100);  // us from the true instant plus the minimum latency, before and after the wild one
}

TEST(PassiveClockMap, AWildStampBackwardOrAFewSecondsOffIsRejectedToo) {
  PassiveClockMap m(1e-4);
  const int64_t off = 1000000000;
  for (int k = 0; k < 100; ++k) EXPECT_NE(m.observe(1000LL * k, 1000LL * k + off + 200), ClockObservation::kRejected);
  EXPECT_EQ(m.observe(100000 + 5000000, 100000 + off + 200), ClockObservation::kRejected);  // 5 s ahead
  EXPECT_EQ(m.observe(100000 - 5000000, 100000 + off + 200), ClockObservation::kRejected);  // 5 s behind
  EXPECT_EQ(m.observe(50000, 100000 + off + 200), ClockObservation::kRejected);             // runs backward
  EXPECT_EQ(m.observe(100000, 100000 + off + 200), ClockObservation::kAccepted);
  EXPECT_EQ(m.toHost(100000), 100000 + off + 200);
  EXPECT_EQ(m.rejected(), 3);
  // A latency spike of 0.5 s is latency, not a wild clock: accepted, and it does not move the offset.
  EXPECT_EQ(m.observe(101000, 101000 + off + 500000), ClockObservation::kAccepted);
  EXPECT_NEAR(static_cast<double>(m.toHost(101000)), 101000.0 + off + 200, 1.0);
}

TEST(PassiveClockMap, AGenuineClockJumpResynchronisesAfterTenAgreeingSamplesOverATenthOfASecond) {
  ClockMapOptions o;  // resync_after 10, resync_span_us 0.1 s, resync_agree_us 20 ms
  PassiveClockMap m(o);
  Stream s;
  for (int k = 0; k < 1000; ++k) m.update(1000LL * k, s.recv(1000LL * k));
  // The device restarts its clock at zero (host time goes on): device time runs backward by 1 s.
  const int64_t jump_host = 1000LL * 1000;
  int resynced_at = -1;
  int64_t worst_after = 0;
  for (int j = 0; j < 500; ++j) {
    const int64_t dev = 1000LL * j, truth = jump_host + dev + s.offset;
    const ClockObservation r = m.observe(dev, s.recv(jump_host + dev));
    if (r == ClockObservation::kResynced && resynced_at < 0) resynced_at = j;
    if (resynced_at >= 0 && j > resynced_at + 200)
      worst_after = std::max(worst_after, std::abs(m.toHost(dev) - truth - 300));
  }
  EXPECT_EQ(resynced_at, 100);  // at 1 kHz the 0.1 s span decides: the 101st agreeing rejected observation
  EXPECT_EQ(m.resyncs(), 1);
  EXPECT_EQ(m.rejected(), 101);
  EXPECT_LT(worst_after, 100);
}

TEST(PassiveClockMap, WildStampsThatDisagreeNeverResync) {
  PassiveClockMap m(1e-4);
  std::mt19937_64 rng(5);
  for (int k = 0; k < 100; ++k) m.update(1000LL * k, 1000LL * k + 7000);
  for (int k = 100; k < 200; ++k) {
    const int64_t wild = static_cast<int64_t>(rng() >> 1);  // random garbage, far from each other
    EXPECT_EQ(m.observe(wild, 1000LL * k + 7000), ClockObservation::kRejected);
  }
  EXPECT_EQ(m.resyncs(), 0);
  EXPECT_EQ(m.observe(200000, 200000 + 7000), ClockObservation::kAccepted);
  EXPECT_EQ(m.toHost(200000), 207000);
}

TEST(PassiveClockMap, ResetStartsAfreshAtTheNextObservation) {
  PassiveClockMap m(1e-4);
  m.update(1000, 5000);
  const int64_t e = m.epoch();
  m.reset();
  EXPECT_FALSE(m.started());
  EXPECT_EQ(m.observe(10, 900000), ClockObservation::kFirst);
  EXPECT_EQ(m.toHost(10), 900000);
  EXPECT_GT(m.epoch(), e);
  EXPECT_EQ(m.rejected(), 0);
}

TEST(PassiveClockMap, ExtremeInt64InputsSaturateWithoutUndefinedBehaviour) {
  // Run under UBSan in CI: any signed overflow here would be reported.
  constexpr int64_t kMax = std::numeric_limits<int64_t>::max(), kMin = std::numeric_limits<int64_t>::min();
  const int64_t vals[] = {kMin, kMin + 1, -1, 0, 1, kMax - 1, kMax, int64_t(1) << 62, -(int64_t(1) << 62)};
  for (int64_t first_dev : vals) {
    for (int64_t first_host : vals) {
      PassiveClockMap m(1e-4);
      m.update(first_dev, first_host);
      for (int64_t d : vals) {
        for (int64_t h : vals) {
          const int64_t t = m.update(d, h);
          (void)t;
          (void)m.toHost(d);
        }
      }
    }
  }
  PassiveClockMap m(1e-4);
  EXPECT_EQ(m.observe(kMin, kMax), ClockObservation::kRejected);  // no offset can come from an overflow
  EXPECT_FALSE(m.started());
  EXPECT_EQ(m.observe(0, 100), ClockObservation::kFirst);
  EXPECT_EQ(m.toHost(kMax), kMax);  // saturates
  EXPECT_EQ(m.observe(kMax, 200), ClockObservation::kRejected);
  EXPECT_EQ(satSub(kMin, 1), kMin);
  EXPECT_EQ(satAdd(kMax, 1), kMax);
  EXPECT_EQ(satAbsDiff(kMin, kMax), kMax);
  EXPECT_EQ(satFromDouble(1e300), kMax);
  EXPECT_EQ(satFromDouble(-1e300), kMin);
  Unwrap32 u;
  u.update(0);
  for (int i = 0; i < 10; ++i) u.update(i % 2 ? 0x7FFFFFFFu : 0u);  // +2^31-1, -(2^31-1), ...: bounded
  EXPECT_EQ(u.update(0), 0);
}

TEST(MonotonicStamps, AStampAtOrBeforeThePreviousIsHeldOneMicrosecondLaterAndCounted) {
  MonotonicStamps s;
  EXPECT_EQ(s.next(100), 100);
  EXPECT_EQ(s.next(100), 101);
  EXPECT_EQ(s.next(50), 102);
  EXPECT_EQ(s.next(200), 200);
  EXPECT_EQ(s.held(), 2);
}

TEST(PassiveClockMap, FollowsADriftOfAFractionOfAMicrosecondPerSample) {
  // 1 kHz, device clock 50 ppm slow: the offset rises 0.05 us per sample, less than the 1 us resolution; the
  // allowance is computed from the last minimum, so it is not rounded away (it once was).
  PassiveClockMap m(1e-4);
  int64_t worst = 0;
  for (int k = 0; k < 100000; ++k) {  // 100 s
    const int64_t host_true = 1000LL * k;
    const int64_t dev = static_cast<int64_t>(std::llround(static_cast<double>(host_true) * (1 - 50e-6)));
    const int64_t mapped = m.update(dev, host_true + 300 + (k % 16 == 0 ? 0 : 700));
    if (k > 16) worst = std::max(worst, std::abs(mapped - host_true - 300));
  }
  EXPECT_LE(worst, 3);  // without the fix: 5000 us behind after 100 s
}

TEST(BatchClockStamper, AUsbStallOfTwoSecondsIsRecoveredWithinTheFlush) {
  // 1 kHz; the adapter stalls 2 s and then delivers the 2000 frames it held at once, in reads of 64 frames: their
  // latencies (up to 2 s) are beyond the map's 1 s tolerance for the first half.
  BatchClockStamper s(ClockMapOptions{});
  std::vector<int64_t> st;
  const int64_t off = 1000000000;
  int64_t prev = 0, worst_after = 0;
  int64_t k = 0;
  auto read = [&](int64_t n, int64_t recv) {
    for (int64_t i = 0; i < n; ++i, ++k) s.add(1000 * k, recv);
    s.finish(st);
    for (int64_t t : st) {
      EXPECT_GT(t, prev);
      prev = t;
    }
  };
  for (int j = 0; j < 3000; ++j) read(1, 1000 * k + off + 300);  // 3 s normal
  const int64_t stall_end = 1000 * (k + 2000) + off + 300;
  for (int j = 0; j < 2000 / 64; ++j) read(64, stall_end + 10 * j);  // the flush
  read(2000 % 64, stall_end + 10 * (2000 / 64));
  for (int j = 0; j < 3000; ++j) {
    read(1, 1000 * k + off + 300);
    if (j > 1000) worst_after = std::max(worst_after, std::abs(prev - (1000 * (k - 1) + off + 300)));
  }
  EXPECT_LE(worst_after, 2);
  // The first half of the flush is rejected (stamped with its receive time, the rest held behind it); they do not
  // agree with each other (their implied offsets fall 1 ms per frame), so the map never re-synchronises to them.
  EXPECT_NEAR(static_cast<double>(s.map().rejected()), 1000, 2);
  EXPECT_EQ(s.map().resyncs(), 0);
  EXPECT_GT(s.held(), 900);
}

TEST(BatchClockStamper, ALowerLatencyFoundLateIsSteppedToWithinTheLagBoundThenSlewed) {
  // 200 Hz, one frame per read. The first 2 s see only reads 5 ms late (a loaded machine after a reconnection);
  // then the latency drops to 0.3 ms. A pure slew at 1 us/ms would leave stamps up to 4.7 ms after their own
  // receive times for 4.7 s; the stamper steps the offset down to max_lag_us (1 ms) behind and slews the rest.
  const StamperOptions opt;
  BatchClockStamper s(ClockMapOptions{}, opt);
  std::vector<int64_t> st;
  const int64_t off = 1000000000;
  int64_t worst_lag = 0, prev = 0, worst_gap = 0, k = 0;
  for (; k < 2000; ++k) {
    const int64_t dev = 5000 * k;
    const int64_t upper = dev + off + (k < 400 ? 5000 : 300);
    s.add(dev, upper);
    s.finish(st);
    worst_lag = std::max(worst_lag, st[0] - upper);
    if (k > 400) worst_gap = std::max(worst_gap, std::abs(st[0] - prev - 5000));
    prev = st[0];
  }
  EXPECT_LE(worst_lag, opt.max_lag_us);         // never more than the bound after its own upper bound
  EXPECT_EQ(s.stepped(), 1);                    // one step: 4.7 ms down to 1 ms behind
  EXPECT_GT(s.slewing(), 100);                  // the last 1 ms slewed in, 5 us per 5 ms sample
  EXPECT_LE(worst_gap, 5);                      // after the step the spacing is the device's within the slew
  EXPECT_EQ(prev, 5000 * (k - 1) + off + 300);  // converged: 1 ms at 1000 ppm takes 1 s of the 8 s
}
