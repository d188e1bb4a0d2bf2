// The encoder microcontroller protocol, the Linux counter records, and 32-bit wrap of counts and clocks.
#include "encoder_decoders.hpp"
#include "linux_counter.hpp"
#include "mcu_protocol.hpp"

#include "mocart/convert.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace mocart;
using namespace mocart::drivers;

namespace {
std::vector<uint8_t> frames(int n, uint32_t seq0 = 0, int32_t step = 25) {
  std::vector<uint8_t> s;
  for (int k = 0; k < n; ++k) {
    McuCounts c;
    c.seq = seq0 + static_cast<uint32_t>(k);
    c.device_time_us = 10000u * static_cast<uint32_t>(k);
    c.left = step * k;
    c.right = -step * k;
    const auto b = encodeMcuCounts(c);
    s.insert(s.end(), b.begin(), b.end());
  }
  return s;
}
encoders_t msg(const Outgoing& o) { return *decode<encoders_t>(o.bytes.data(), o.bytes.size()); }
}  // namespace

TEST(McuProtocol, FrameLayoutIsTheDocumentedOne) {
  McuCounts c;
  c.seq = 0x01020304;
  c.device_time_us = 0xA0B0C0D0;
  c.left = -2;
  c.right = 7;
  c.flags = 4;
  const auto b = encodeMcuCounts(c);
  EXPECT_EQ(b.size(), 23u);
  EXPECT_EQ(b[0], 0xA5);
  EXPECT_EQ(b[1], 0x5A);
  EXPECT_EQ(b[2], 1);
  EXPECT_EQ(b[3], 17);
  EXPECT_EQ(b[4], 0x04);   // little-endian sequence
  EXPECT_EQ(b[12], 0xFE);  // -2
  EXPECT_EQ(b[20], 4);
  McuParser p;
  std::vector<McuCounts> out;
  p.feed(b.data(), b.size(), out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].seq, 0x01020304u);
  EXPECT_EQ(out[0].left, -2);
  EXPECT_EQ(out[0].right, 7);
}

TEST(McuProtocol, AnyChunkingGarbageAndFlippedBits) {
  auto s = frames(400);
  std::mt19937 rng(5);
  for (int chunk : {1, 5, 23, 1000}) {
    McuParser p;
    std::vector<McuCounts> out;
    for (size_t i = 0; i < s.size(); i += static_cast<size_t>(chunk))
      p.feed(s.data() + i, std::min(s.size() - i, static_cast<size_t>(chunk)), out);
    ASSERT_EQ(out.size(), 400u);
    EXPECT_EQ(out[399].left, 25 * 399);
  }
  std::vector<uint8_t> g = {0xA5, 0x5A, 0x01};  // a sync look-alike, then garbage
  for (int i = 0; i < 40; ++i) g.push_back(static_cast<uint8_t>(rng()));
  g.insert(g.end(), s.begin(), s.end());
  for (int j = 0; j < 100; ++j) g[50 + rng() % (g.size() - 50)] ^= static_cast<uint8_t>(1u << (rng() % 8));
  McuParser p;
  std::vector<McuCounts> out;
  p.feed(g.data(), g.size(), out);
  EXPECT_GT(out.size(), 250u);
  EXPECT_LT(out.size(), 400u);
  EXPECT_GT(p.counters().crc_errors, 0);
  for (const auto& c : out) EXPECT_EQ(c.left, -c.right);  // nothing damaged got through
}

TEST(McuDecoder, CountsAndDeviceClockUnwrapAcrossTheir32BitRange) {
  EncoderDeviceConfig cfg;
  McuDecoder d(cfg);
  std::vector<Outgoing> out;
  const int32_t start = INT32_MAX - 50;
  for (int k = 0; k < 5; ++k) {
    McuCounts c;
    c.seq = static_cast<uint32_t>(k);
    c.device_time_us = 0xFFFFFFFFu - 15000u + 10000u * static_cast<uint32_t>(k);  // wraps after the 2nd frame
    c.left = static_cast<int32_t>(static_cast<uint32_t>(start) + 40u * static_cast<uint32_t>(k));  // wraps too
    c.right = 10 * k;
    const auto b = encodeMcuCounts(c);
    d.decode(b.data(), b.size(), 1000000000 + 10000LL * k, out);
  }
  ASSERT_EQ(out.size(), 5u);
  const auto m0 = msg(out[0]), m4 = msg(out[4]);
  EXPECT_EQ(m4.left_count - m0.left_count, 160);  // no jump of 2^32
  EXPECT_EQ(m4.device_utime - m0.device_utime, 40000);
  EXPECT_EQ(m4.utime - m0.utime, 40000);  // mapped to host time at the device's pace
  EXPECT_EQ(d.seqGaps(), 0);
}

TEST(McuDecoder, SequenceGapsAreCountedAndAResetKeepsCountsContinuous) {
  EncoderDeviceConfig cfg;
  McuDecoder d(cfg);
  std::vector<Outgoing> out;
  auto feed = [&](uint32_t seq, int32_t l, uint8_t flags) {
    McuCounts c;
    c.seq = seq;
    c.device_time_us = seq * 10000u;
    c.left = l;
    c.right = l;
    c.flags = flags;
    const auto b = encodeMcuCounts(c);
    d.decode(b.data(), b.size(), 1000000 + 10000LL * static_cast<int64_t>(out.size()), out);
  };
  feed(10, 100, 0);
  feed(11, 110, 0);
  feed(15, 150, 0);  // 12, 13, 14 lost
  feed(0, 5, 4);     // the board rebooted: its counters restart at 0
  EXPECT_EQ(d.seqGaps(), 3);
  EXPECT_EQ(msg(out[3]).left_count, 155);
}

TEST(LinuxCounter, EventRecordsPairIntoOneLatchedSample) {
  EncoderDeviceConfig cfg;  // left = count0, right = count1
  cfg.right_sign = -1;
  CounterEventDecoder d(cfg);
  std::vector<uint8_t> s;
  for (int k = 0; k < 3; ++k) {
    for (int id : {0, 1}) {
      CounterEvent e;
      e.timestamp_ns = 5000000000ULL + 10000000ULL * static_cast<uint64_t>(k);
      e.value = static_cast<uint64_t>(1000 * k + id);
      e.parent = static_cast<uint8_t>(id);
      const auto b = encodeCounterEvent(e);
      s.insert(s.end(), b.begin(), b.end());
    }
  }
  EXPECT_EQ(s.size(), 6u * 24u);
  std::vector<Outgoing> out;
  for (size_t i = 0; i < s.size(); i += 7) d.decode(s.data() + i, std::min<size_t>(7, s.size() - i), 9000000000, out);
  ASSERT_EQ(out.size(), 3u);
  const auto m = msg(out[2]);
  EXPECT_EQ(m.left_count - msg(out[0]).left_count, 2000);
  EXPECT_EQ(m.right_count - msg(out[0]).right_count, -2000);
  EXPECT_EQ(m.device_utime, 5020000);  // CLOCK_MONOTONIC us
  EXPECT_EQ(d.errors(), 0);
}

TEST(LinuxCounter, SysfsLinesAndBadLines) {
  EncoderDeviceConfig cfg;
  SysfsDecoder d(cfg);
  std::vector<Outgoing> out;
  const std::string s = "10 20\nbogus\n4294967295 5\n3 6\n";  // left wraps from 2^32-1 to 3
  d.decode(reinterpret_cast<const uint8_t*>(s.data()), s.size(), 77, out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(d.errors(), 1);
  EXPECT_EQ(msg(out[2]).left_count - msg(out[1]).left_count, 4);
  EXPECT_EQ(msg(out[0]).utime, 77);
}
