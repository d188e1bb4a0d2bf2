// Gyro stamps from the device's output clock: frames that arrive in bursts (16 ms USB latency timer),
// with garbage, bad-CRC frames and lost frames, are stamped at the device's period, strictly increasing.
#include "gyro_decoders.hpp"
#include "kvh_format_a.hpp"

#include "mocart/convert.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

using namespace mocart;
using namespace mocart::drivers;

namespace {
constexpr double kByteUs = 10.0e6 / 921600;  // 10.85 us per byte at 921600 Bd

// A device on a wire: every byte gets its arrival time on the host side of the UART.
struct Wire {
  std::vector<uint8_t> bytes;
  std::vector<double> t;  // arrival of each byte, us (host time)
  void put(const uint8_t* b, size_t n, double start) {
    for (size_t i = 0; i < n; ++i) {
      bytes.push_back(b[i]);
      t.push_back(start + static_cast<double>(i + 1) * kByteUs);
    }
  }
};

struct Truth {
  std::vector<double> sample_us;     // host instant of each good frame's sample, in order
  std::vector<int64_t> lost_before;  // frames lost just before it
};

// A KVH at 1000 Hz: sample k at t0 + k ms, its frame starts 20 us later. bad: frames sent with a wrong CRC;
// garbage: random bytes in the gap after some frames.
Wire kvhDevice(int n, double t0, const std::vector<int>& bad, int garbage_every, Truth& truth, uint64_t seed,
               double period_us = 1000.0) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  Wire w;
  int64_t lost = 0;
  for (int k = 0; k < n; ++k) {
    const double ts = t0 + period_us * k;
    KvhAFrame f;
    f.gyro = {0, 0, 0.25f};
    f.status = 0x77;
    f.seq = static_cast<uint8_t>(k & 127);
    auto b = encodeKvhA(f);
    const bool is_bad = std::find(bad.begin(), bad.end(), k) != bad.end();
    if (is_bad) {
      b[10] ^= 0x10;  // the CRC no longer matches
      ++lost;
    } else {
      truth.sample_us.push_back(ts);
      truth.lost_before.push_back(lost);
      lost = 0;
    }
    w.put(b.data(), b.size(), ts + 20);
    if (garbage_every > 0 && k % garbage_every == garbage_every - 1) {
      std::vector<uint8_t> g(1 + rng() % 20);
      for (auto& x : g) x = static_cast<uint8_t>(rng());
      w.put(g.data(), g.size(), ts + 20 + 36 * kByteUs + 50);
    }
  }
  return w;
}

// Reads as a USB adapter with a 16 ms latency timer delivers them: at every boundary (16 ms apart) everything that
// has arrived, cut anywhere (partial frames included), received up to jitter_us later (scheduling).
std::vector<gyro_t> readInChunks(ByteDecoder& d, const Wire& w, double chunk_us, double jitter_us, uint64_t seed) {
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::uniform_real_distribution<double> jit(0, jitter_us);
  std::vector<gyro_t> got;
  std::vector<Outgoing> out;
  size_t i = 0;
  for (double b = std::floor(w.t[0] / chunk_us + 1) * chunk_us; i < w.bytes.size(); b += chunk_us) {
    const double read_at = b + jit(rng);
    size_t j = i;
    while (j < w.bytes.size() && w.t[j] <= b) ++j;
    if (j == i) continue;
    out.clear();
    d.decode(w.bytes.data() + i, j - i, static_cast<int64_t>(std::llround(read_at)), out);
    for (const auto& o : out) got.push_back(*decode<gyro_t>(o.bytes.data(), o.bytes.size()));
    i = j;
  }
  return got;
}

struct StampStats {
  double worst_spacing = 0, worst_err = -1e9, min_err = 1e9;
  int64_t off_spacing = 0;  // spacings more than 5 us from the device period
};
StampStats check(const std::vector<gyro_t>& got, const Truth& truth, double period_us, size_t converged,
                 int64_t max_after_recv = 0) {
  StampStats st;
  for (size_t k = 1; k < got.size(); ++k) {
    EXPECT_GT(got[k].utime, got[k - 1].utime) << k;  // strictly increasing, always
    const double steps = 1.0 + static_cast<double>(truth.lost_before[k]);
    EXPECT_NEAR(got[k].dt_s, steps * 1e-3, 1e-12);
    EXPECT_EQ(got[k].device_utime - got[k - 1].device_utime, static_cast<int64_t>(steps) * 1000);  // counter x 1 ms
    EXPECT_LE(got[k].utime, got[k].recv_utime + max_after_recv);
    if (k < converged) continue;
    const double dev = std::abs(static_cast<double>(got[k].utime - got[k - 1].utime) - steps * period_us);
    st.worst_spacing = std::max(st.worst_spacing, dev);
    if (dev > 5) ++st.off_spacing;
    const double err = static_cast<double>(got[k].utime) - truth.sample_us[k];
    st.worst_err = std::max(st.worst_err, err);
    st.min_err = std::min(st.min_err, err);
  }
  return st;
}
int64_t counterOf(const Counters& cs, const std::string& k) {
  for (const auto& [n, v] : cs)
    if (n == k) return v;
  return -1;
}
}  // namespace

TEST(KvhStamps, BurstsOf16msWithGarbageAndBadFramesKeepTheDevicePeriod) {
  GyroDeviceConfig c;                        // kvh_format_a, 921600 Bd, 1000 Hz
  for (double period : {1000.0, 1000.05}) {  // exact, and a device clock 50 ppm slow
    KvhADecoder d(c);
    Truth truth;
    const std::vector<int> bad = {500, 1001, 1002, 1003, 2500};
    const Wire w = kvhDevice(20000, 1.7e15, bad, 7, truth, 1, period);
    const auto got = readInChunks(d, w, 16000, 300, 2);
    ASSERT_EQ(got.size(), truth.sample_us.size());  // every good frame decoded, every bad one rejected
    const auto cs = d.counters();
    EXPECT_GT(counterOf(cs, "crc_errors"), 0);
    EXPECT_EQ(counterOf(cs, "device_seq_gaps"), 5);
    EXPECT_EQ(counterOf(cs, "clock_rejected"), 0);
    EXPECT_EQ(counterOf(cs, "stamps_held"), 0);
    // Converged after 1 s (1000 samples, StamperOptions::converge_us): from then on every spacing is the device's.
    const StampStats st = check(got, truth, period, 1000);
    EXPECT_LE(st.worst_spacing, 5.0) << period;
    // Stamp minus the true sample instant: the frame went out 20 us after the sample, so 20 us is the truth for
    // the map; the reads cut at 16 ms only bound it within the gap between frames (~0.6 ms).
    EXPECT_GE(st.min_err, 20 - 1) << period;  // never before the frame went out: observations are upper bounds
    EXPECT_LT(st.worst_err, 20 + 700) << period;
    // The old rule (receive time of the frame's end minus its wire time) put these up to 9.5 ms late.
    int64_t worst_recv = 0;
    for (size_t k = 0; k < got.size(); ++k) worst_recv = std::max(worst_recv, got[k].recv_utime - got[k].utime);
    EXPECT_GT(worst_recv, 9000);
  }
}

TEST(KvhStamps, AFastDeviceClockUnder16msReadsIsSlewedNotStepped) {
  // With a device 50 ppm fast the phase of the 16 ms reads drifts 0.8 us per read; each time it wraps (every
  // ~20 s) a frame ends just before a read and the map finds a latency up to 0.6 ms lower at once. The stamper
  // slews that in at 1 us per ms, so the spacing stays the device's; meanwhile stamps trail by what is left.
  GyroDeviceConfig c;
  KvhADecoder d(c);
  Truth truth;
  const Wire w = kvhDevice(60000, 1.7e15, {}, 0, truth, 1, 999.95);
  const auto got = readInChunks(d, w, 16000, 0, 2);
  ASSERT_EQ(got.size(), truth.sample_us.size());
  const StampStats st = check(got, truth, 999.95, 1000, 700);
  EXPECT_LE(st.worst_spacing, 5.0);
  EXPECT_GE(st.min_err, 20 - 1);
  EXPECT_LT(st.worst_err, 20 + 1100);
  EXPECT_GT(counterOf(d.counters(), "stamps_slewed"), 0);
  EXPECT_EQ(counterOf(d.counters(), "stamps_held"), 0);
}

TEST(KvhStamps, WholeBurstsInOneReadAndLostFramesAcrossTheCounterWrap) {
  // 16 frames per read (the fake device's --burst mode), one receive time for the whole burst.
  GyroDeviceConfig c;
  KvhADecoder d(c);
  Truth truth;
  std::vector<int> bad;
  for (int k = 300; k < 300 + 200; ++k) bad.push_back(k);  // 200 frames in a row corrupted: more than a wrap
  const Wire w = kvhDevice(2000, 1.0e12, bad, 0, truth, 3);
  std::vector<gyro_t> got;
  std::vector<Outgoing> out;
  const size_t frame = 36;
  for (size_t i = 0; i < w.bytes.size(); i += 16 * frame) {
    const size_t n = std::min(16 * frame, w.bytes.size() - i);
    out.clear();
    d.decode(w.bytes.data() + i, n, static_cast<int64_t>(std::llround(w.t[i + n - 1] + 200)), out);
    for (const auto& o : out) got.push_back(*decode<gyro_t>(o.bytes.data(), o.bytes.size()));
  }
  ASSERT_EQ(got.size(), truth.sample_us.size());
  for (size_t k = 1; k < got.size(); ++k) {
    ASSERT_GT(got[k].utime, got[k - 1].utime);
    const double steps = 1.0 + static_cast<double>(truth.lost_before[k]);
    EXPECT_NEAR(static_cast<double>(got[k].utime - got[k - 1].utime), steps * 1000, 5.0) << k;
    EXPECT_NEAR(static_cast<double>(got[k].utime) - truth.sample_us[k], 20 + 200, 5.0) << k;
  }
  EXPECT_EQ(d.seqGaps(), 200);  // 72 from the counter, 128 from the bytes on the wire
  auto cs = d.counters();
  EXPECT_NE(std::find(cs.begin(), cs.end(), std::pair<std::string, int64_t>{"counter_wraps_from_bytes", 1}), cs.end());
}

TEST(KvhStamps, AReconnectionRestartsTheDeviceClock) {
  GyroDeviceConfig c;
  KvhADecoder d(c);
  Truth t1, t2;
  const Wire a = kvhDevice(100, 1.0e12, {}, 0, t1, 4);
  const Wire b = kvhDevice(100, 1.0e12 + 5.5e6, {}, 0, t2, 5);  // the device was off 5.4 s, its counter restarted
  std::vector<Outgoing> out;
  d.decode(a.bytes.data(), a.bytes.size(), static_cast<int64_t>(a.t.back()), out);
  d.streamRestarted();
  d.decode(b.bytes.data(), b.bytes.size(), static_cast<int64_t>(b.t.back()), out);
  ASSERT_EQ(out.size(), 200u);
  const auto last = *decode<gyro_t>(out.back().bytes.data(), out.back().bytes.size());
  EXPECT_NEAR(static_cast<double>(last.utime) - t2.sample_us.back(), 20, 2);
  auto cs = d.counters();
  EXPECT_NE(std::find(cs.begin(), cs.end(), std::pair<std::string, int64_t>{"clock_rejected", 0}), cs.end());
}

TEST(Dsp3000Stamps, LinesInBurstsKeepTheOutputPeriodAndBadLinesKeepTheirSlot) {
  GyroDeviceConfig c;
  c.protocol = "dsp3000";  // 38400 Bd, 100 lines/s
  Dsp3000Decoder d(c);
  const double byte_us = 10.0e6 / 38400;
  std::vector<uint8_t> bytes;
  std::vector<double> t;
  std::vector<double> truth;
  std::vector<int> slots;
  int lost = 0;
  bytes.push_back('\n');
  t.push_back(0);
  for (int k = 0; k < 1000; ++k) {
    const double ts = 1.0e12 + 10000.0 * k;
    std::string line = "      " + std::to_string(0.5 + 0.001 * (k % 7)) + "   1\r\n";
    if (k == 400 || k == 401) line = "   0.5x1   1\r\n", ++lost;  // bad lines: they keep their slot
    if (k == 700) line.pop_back();                                // a lost line end: lines 700 and 701 merged
    if (k == 700 || k == 701) ++lost;
    if (!(k == 400 || k == 401 || k == 700 || k == 701)) truth.push_back(ts), slots.push_back(1 + lost), lost = 0;
    for (size_t i = 0; i < line.size(); ++i)
      bytes.push_back(static_cast<uint8_t>(line[i])), t.push_back(ts + static_cast<double>(i + 1) * byte_us);
  }
  // 16 ms chunks
  std::vector<gyro_t> got;
  std::vector<Outgoing> out;
  size_t i = 0;
  for (double b = 1.0e12; i < bytes.size(); b += 16000) {
    size_t j = i;
    while (j < bytes.size() && t[j] <= b) ++j;
    if (j == i) continue;
    out.clear();
    d.decode(bytes.data() + i, j - i, static_cast<int64_t>(b), out);
    for (const auto& o : out) got.push_back(*decode<gyro_t>(o.bytes.data(), o.bytes.size()));
    i = j;
  }
  ASSERT_EQ(got.size(), truth.size());
  for (size_t k = 1; k < got.size(); ++k) {
    ASSERT_GT(got[k].utime, got[k - 1].utime);
    EXPECT_EQ(got[k].device_utime - got[k - 1].device_utime, 10000 * slots[k]) << k;
    // After 1 s (100 lines): within 11 us of the period: the map's offset creeps up 1 us per line (100 ppm of
    // 10 ms) between its best observations (every 8 lines here: 16 ms reads, 10 ms lines), and a drop is slewed
    // at 1000 ppm = 10 us per line.
    if (k >= 100) {
      EXPECT_NEAR(static_cast<double>(got[k].utime - got[k - 1].utime), 10000.0 * slots[k], 11.0) << k;
      // Stamp minus truth: the reads' best phase (a read 0.8 ms after a line end) bounds it; never early.
      EXPECT_GE(static_cast<double>(got[k].utime) - truth[k], -2) << k;
      EXPECT_LE(static_cast<double>(got[k].utime) - truth[k], 810) << k;
    }
  }
}
