// Device clocks in the drivers: a wild QTM timestamp or encoder-board time is rejected and counted and
// the stream's stamps stay on the truth; a restarted stream re-synchronises; the host clock absorbs a wall step.
#include "encoder_decoders.hpp"
#include "mcu_protocol.hpp"
#include "mocap_decoders.hpp"
#include "qtm_protocol.hpp"

#include "mocap_messages.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/clock_sync.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace mocart;
using namespace mocart::drivers;

namespace {
int64_t counterOf(const Counters& cs, const std::string& k) {
  for (const auto& [n, v] : cs)
    if (n == k) return v;
  return -1;
}
QtmFrame qtmFrame(uint32_t n, uint64_t ts) {
  QtmFrame f;
  f.frame_number = n;
  f.timestamp_us = ts;
  f.component = QtmComponent::k3d;
  QtmMarker m;
  m.x_mm = 100, m.y_mm = 0, m.z_mm = 30;
  f.markers.push_back(m);
  return f;
}
}  // namespace

TEST(QtmClock, OneWildTimestampIsRejectedAndLaterStampsStayOnTheTruth) {
  // The finding: one QTM frame stamped 2^40 us shifted every later stamp by -1.1e12 us, for good.
  MocapDeviceConfig cfg;
  QtmDecoder d(cfg);
  const int64_t offset = 1700000000000000;
  std::vector<Outgoing> out;
  for (uint32_t n = 1; n <= 400; ++n) {
    const uint64_t ts = n == 200 ? (uint64_t(1) << 40) : 10000ULL * n;
    const auto b = encodeQtmData(qtmFrame(n, ts), false);
    d.decode(b.data(), b.size(), offset + 10000LL * n + 400 + (n % 5) * 100, out);
  }
  const std::vector<mocap_points_t> points = test::mocapPoints(out);
  ASSERT_EQ(points.size(), 400u);
  for (size_t i = 0; i < points.size(); ++i) {
    const mocap_points_t* m = &points[i];
    const int64_t truth = offset + 10000LL * (static_cast<int64_t>(i) + 1) + 400;
    if (i == 199) {
      EXPECT_EQ(m->utime, m->recv_utime);            // the wild one: stamped with its receive time
      EXPECT_EQ(m->device_utime, int64_t(1) << 40);  // the device's own value kept as sent
    } else if (i >= 4) {
      // From the first minimum-latency frame on (n = 5); the offset creeps 100 ppm between minima (up to 10 us
      // here, where the wild frame took the place of one).
      EXPECT_NEAR(static_cast<double>(m->utime), static_cast<double>(truth), 11.0) << i;
    }
  }
  EXPECT_EQ(counterOf(d.counters(), "clock_rejected"), 1);
  EXPECT_EQ(counterOf(d.counters(), "clock_resyncs"), 0);
}

TEST(QtmClock, ATimestampBeyondInt64IsWildNotUndefined) {
  MocapDeviceConfig cfg;
  QtmDecoder d(cfg);
  std::vector<Outgoing> out;
  for (uint32_t n = 1; n <= 20; ++n) {
    const uint64_t ts = n == 10 ? ~uint64_t(0) : 10000ULL * n;
    const auto b = encodeQtmData(qtmFrame(n, ts), false);
    d.decode(b.data(), b.size(), 5000000 + 10000LL * n, out);
  }
  EXPECT_EQ(counterOf(d.counters(), "clock_rejected"), 1);
  EXPECT_EQ(test::mocapPoints(out).back().utime, 5000000 + 10000LL * 20);
}

TEST(QtmClock, ANewConnectionStartsTheMapAfreshAndAJumpWithoutOneResyncs) {
  MocapDeviceConfig cfg;
  QtmDecoder d(cfg);
  std::vector<Outgoing> out;
  auto feed = [&](uint32_t n, uint64_t ts, int64_t host) {
    const auto b = encodeQtmData(qtmFrame(n, ts), false);
    d.decode(b.data(), b.size(), host, out);
    return test::mocapPoints(out).back();
  };
  for (uint32_t n = 1; n <= 100; ++n) feed(n, 10000ULL * n, 9000000000 + 10000LL * n + 300);
  // QTM restarted (its clock at 0 again) and the client reconnected: the first frame re-synchronises.
  d.streamRestarted();
  EXPECT_EQ(feed(1, 0, 9100000000).utime, 9100000000);
  EXPECT_EQ(feed(2, 10000, 9100010000).utime, 9100010000);
  EXPECT_EQ(counterOf(d.counters(), "clock_rejected"), 0);
  // Its clock jumps 30 s ahead on the same connection: rejected (stamped with receive times), and after 10
  // agreeing rejected frames over 0.1 s the map re-synchronises to the new clock.
  int64_t resynced_at = -1;
  for (uint32_t n = 3; n < 60; ++n) {
    const int64_t host = 9100000000 + 10000LL * n;
    const auto m = feed(n, 10000ULL * n + (n >= 5 ? 30000000ULL : 0), host);
    if (resynced_at < 0 && counterOf(d.counters(), "clock_resyncs") == 1) resynced_at = n;
    if (n >= 5 && n < 15) {
      EXPECT_EQ(m.utime, host) << n;  // rejected: receive time
    }
    if (n > 15) {
      EXPECT_EQ(m.utime, host) << n;  // re-synchronised: the new clock maps to the truth
    }
  }
  EXPECT_EQ(resynced_at, 15);  // frames 5..15: 11 frames, 0.1 s
  EXPECT_EQ(counterOf(d.counters(), "clock_rejected"), 11);
}

TEST(McuClock, AWildBoardTimeIsRejectedAndAResetKeepsTheConfiguredDrift) {
  EncoderDeviceConfig cfg;
  McuDecoder d(cfg);
  std::vector<Outgoing> out;
  auto feed = [&](uint32_t seq, uint32_t dev, uint8_t flags, int64_t host) {
    McuCounts c;
    c.seq = seq;
    c.device_time_us = dev;
    c.left = static_cast<int32_t>(seq);
    c.right = static_cast<int32_t>(seq);
    c.flags = flags;
    const auto b = encodeMcuCounts(c);
    d.decode(b.data(), b.size(), host, out);
    return *decode<encoders_t>(out.back().bytes.data(), out.back().bytes.size());
  };
  const int64_t off = 1700000000000000;
  int64_t first = 0;
  for (uint32_t k = 0; k < 100; ++k) {
    const uint32_t dev = k == 50 ? 0x70000000u : 10000u * k;  // one corrupted-but-CRC-valid time, 31 min ahead
    const auto m = feed(k, dev, 0, off + 10000LL * k + 500);
    if (k == 0) first = m.utime;
    if (k != 50) {
      EXPECT_EQ(m.utime - first, 10000LL * k) << k;
    }
  }
  EXPECT_EQ(counterOf(d.counters(), "clock_rejected"), 1);
}

TEST(HostClock, AWallClockStepNeverReordersStampsAndIsAbsorbedAt500ppm) {
  HostClockSlew c(5e-4, 100000);
  int64_t wall_offset = 1700000000000000;  // wall = mono + this
  int64_t prev = 0;
  for (int64_t mono = 0; mono <= 3000000000; mono += 10000) {  // 3000 s in 10 ms steps
    if (mono == 1000000000) wall_offset -= 1000000;            // the wall clock steps back 1 s at 1000 s
    const int64_t t = c.now(mono, [&] { return mono + wall_offset; });
    ASSERT_GT(t, prev) << mono;
    if (mono > 0) {
      ASSERT_GE(t - prev, 10000 - 50) << mono;  // within 500 ppm of the monotonic over each 0.1 s check
    }
    prev = t;
    if (mono == 999990000) {
      EXPECT_EQ(t, mono + 1700000000000000);
    }
    if (mono == 1500000000) {
      EXPECT_NEAR(static_cast<double>(t - mono - wall_offset), 1000000 - 250000, 100);
    }
    if (mono == 3000000000) {
      EXPECT_EQ(t, mono + wall_offset);  // absorbed after 2000 s
    }
  }
}
