// The offline hot path: the log reader's own buffer (events across it and larger than it, a log that grows
// while read), and no heap allocation per message in the reader, the writer, the wire check, the mocap decode into a
// kept frame, the markers' encode into a kept message and placing a frame into kept world markers; each of the kept
// forms gives the same bytes or values as the allocating one.
#include "alloc_probe.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/smoothed_markers.hpp"
#include "mocart/logio.hpp"
#include "mocart/wire.hpp"

#include <gtest/gtest.h>

#include "log_files.hpp"

#include <unistd.h>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <variant>

using namespace mocart;
using mocart::test::allocationCount;
using mocart::test::plain;

namespace {

std::string tempPath() { return mocart::test::tempLogPath("hot"); }

/// A frame of n markers; every third label longer than std::string's in-place buffer (a heap string when copied).
MocapFrame frame(int n, int64_t t_us) {
  MocapFrame f;
  f.time_us = t_us;
  f.seq = t_us / 5000;
  f.frame_number = f.seq;
  for (int i = 0; i < n; ++i) {
    Marker m;
    m.label = (i % 3 == 0 ? "SUBJECT_LEFT_FOREFOOT_" : "M") + std::to_string(i);
    m.id = i;
    m.p_m = {0.5 + 0.01 * i, -0.2 + 0.003 * i, 0.05 * (i % 7)};
    m.visible = i % 11 != 5;
    m.residual_m = 3e-4;
    f.markers.push_back(m);
  }
  return f;
}

std::vector<uint8_t> frameBytes(int n, int64_t t_us) { return encode(toLcm(frame(n, t_us))); }

CartPose pose(int64_t t_us) {
  CartPose p;
  p.time_us = t_us;
  p.method = Method::kFusedSmoothed;
  p.x_m = 3.0;
  p.y_m = -1.5;
  p.yaw_rad = 0.7;
  return p;
}

}  // namespace

// 3,000 events of 1 kB and one of 3 MiB: events straddle the reader's 1 MiB buffer, and one is larger than it.
TEST(HotPath, TheReaderReadsEventsAcrossItsBufferAndOneLargerThanIt) {
  const std::string p = tempPath();
  constexpr int kEvents = 3000;
  constexpr size_t kBig = 3u << 20;
  {
    LogWriter w(p, plain());
    for (int i = 0; i < kEvents; ++i) {
      w.write(i, i % 2 ? "GYRO" : "MOCAP", std::vector<uint8_t>(1000 + static_cast<size_t>(i % 7), uint8_t(i)));
      if (i == 1234) w.write(-1, "BIG", std::vector<uint8_t>(kBig, 0xAB));
    }
  }
  LogReader r(p);
  LogEvent ev;
  int n = 0;
  bool big = false;
  while (r.next(ev)) {
    if (ev.channel == "BIG") {
      big = true;
      EXPECT_EQ(ev.data.size(), kBig);
      EXPECT_EQ(ev.data.front(), 0xAB);
      EXPECT_EQ(ev.data.back(), 0xAB);
      continue;
    }
    ASSERT_EQ(ev.timestamp_us, n);
    ASSERT_EQ(ev.channel, n % 2 ? "GYRO" : "MOCAP");
    ASSERT_EQ(ev.data.size(), 1000u + static_cast<size_t>(n % 7));
    ASSERT_EQ(ev.data.back(), uint8_t(n));
    ++n;
  }
  EXPECT_EQ(n, kEvents);
  EXPECT_TRUE(big);
  EXPECT_EQ(r.stats().events, kEvents + 1);
  EXPECT_FALSE(r.stats().truncated);
  EXPECT_EQ(r.position(), r.fileSize());
  std::remove(p.c_str());
}

// A recorder still writing: the reader's end is the file's end now, and the next call reads what came since.
TEST(HotPath, AGrowingLogIsReadOnPastItsEarlierEnd) {
  const std::string p = tempPath(), q = tempPath();
  {
    LogWriter w(p, plain());
    w.write(1, "A", std::vector<uint8_t>{1});
  }
  {
    LogWriter w(q, plain());
    w.write(2, "B", std::vector<uint8_t>(2000, 2));
  }
  std::ifstream src(q, std::ios::binary);
  const std::vector<char> more((std::istreambuf_iterator<char>(src)), std::istreambuf_iterator<char>());
  LogReader r(p);
  LogEvent ev;
  ASSERT_TRUE(r.next(ev));
  EXPECT_FALSE(r.next(ev));
  EXPECT_FALSE(r.stats().truncated);
  {
    std::ofstream out(p, std::ios::binary | std::ios::app);
    out.write(more.data(), 100);  // half an event: a truncated tail for now
  }
  EXPECT_FALSE(r.next(ev));
  EXPECT_TRUE(r.stats().truncated);
  {
    std::ofstream out(p, std::ios::binary | std::ios::app);
    out.write(more.data() + 100, static_cast<std::streamsize>(more.size() - 100));
  }
  ASSERT_TRUE(r.next(ev));
  EXPECT_EQ(ev.channel, "B");
  EXPECT_EQ(ev.data.size(), 2000u);
  EXPECT_EQ(ev.offset, 28 + 1 + 1);
  EXPECT_FALSE(r.next(ev));
  std::remove(p.c_str());
  std::remove(q.c_str());
}

// 20,000 events of 200 B (4 MB: several buffer refills and writer flushes): after the first 5,000, reading and writing
// allocate nothing.
TEST(HotPath, TheReaderAndTheWriterAllocateNothingPerEvent) {
  const std::string p = tempPath(), q = tempPath();
  constexpr int kEvents = 20000, kWarm = 5000;
  {
    LogWriter w(p);
    const std::vector<uint8_t> b(200, 7);
    size_t before = 0;
    for (int i = 0; i < kEvents; ++i) {
      if (i == kWarm) before = allocationCount();
      w.write(i, "MOCAP", b);
    }
    EXPECT_EQ(allocationCount() - before, 0u) << "writer";
  }
  LogReader r(p);
  LogWriter w(q);
  LogEvent ev;
  size_t before = 0;
  int n = 0;
  while (r.next(ev)) {
    w.write(ev.timestamp_us, ev.channel, ev.data);
    if (++n == kWarm) before = allocationCount();
  }
  EXPECT_EQ(n, kEvents);
  EXPECT_EQ(allocationCount() - before, 0u) << "reader and writer";
  std::remove(p.c_str());
  std::remove(q.c_str());
}

TEST(HotPath, TheWireCheckOfAFiftyMarkerFrameAllocatesNothing) {
  const auto b = frameBytes(50, 1000);
  ASSERT_FALSE(wire::check<mocap_frame_t>(b.data(), b.size()));  // well formed
  const size_t before = allocationCount();
  for (int i = 0; i < 100; ++i) {
    if (wire::check<mocap_frame_t>(b.data(), b.size())) ADD_FAILURE();
  }
  EXPECT_EQ(allocationCount() - before, 0u);
}

TEST(HotPath, AMocapFrameDecodedIntoAKeptFrameIsDecodeInputsAndAllocatesNothing) {
  MocapFrame kept;
  std::vector<std::vector<uint8_t>> msgs;
  // Sizes changing (the values must follow), then a stream's steady size of 50 markers, as a mocap system sends them:
  // there, no allocation. (A size change allocates again the long labels of the markers dropped and re-added: the
  // generated decoder's std::vector::resize destroys them.)
  for (int i = 0; i < 10; ++i) msgs.push_back(frameBytes(i % 2 ? 50 : 12, 5000 * i));
  for (int i = 10; i < 30; ++i) msgs.push_back(frameBytes(50, 5000 * i));
  size_t allocs = 0;
  for (size_t i = 0; i < msgs.size(); ++i) {
    const auto& b = msgs[i];
    const size_t before = allocationCount();
    ASSERT_TRUE(decodeMocapInto(b.data(), b.size(), kept));
    if (i > 10) allocs += allocationCount() - before;
    const auto in = decodeInput(Stream::kMocap, b.data(), b.size());
    ASSERT_TRUE(in);
    const MocapFrame& f = std::get<MocapFrame>(*in);
    ASSERT_EQ(kept.markers.size(), f.markers.size());
    EXPECT_EQ(kept.time_us, f.time_us);
    EXPECT_EQ(kept.seq, f.seq);
    EXPECT_EQ(kept.frame_number, f.frame_number);
    for (size_t k = 0; k < f.markers.size(); ++k) {
      EXPECT_EQ(kept.markers[k].label, f.markers[k].label);
      EXPECT_EQ(kept.markers[k].id, f.markers[k].id);
      EXPECT_EQ(kept.markers[k].p_m, f.markers[k].p_m);
      EXPECT_EQ(kept.markers[k].visible, f.markers[k].visible);
      EXPECT_EQ(kept.markers[k].residual_m, f.markers[k].residual_m);
    }
  }
  EXPECT_EQ(allocs, 0u);
  std::vector<uint8_t> bad = msgs[0];
  bad.pop_back();
  EXPECT_FALSE(decodeMocapInto(bad.data(), bad.size(), kept));
}

// The kept forms of placing and encoding a frame: the same bytes as the allocating ones, frame sizes changing, and
// no allocation for a stream of frames of one size.
TEST(HotPath, MarkersPlacedAndEncodedIntoKeptBuffersAreTheSameBytesAndAllocateNothing) {
  WorldMarkers wm;
  std::vector<uint8_t> bytes;
  const CartPose p = pose(0);
  const MocapFrame warm = frame(50, 0);
  placeMarkers(warm, p, 10.0, wm);
  encodeMarkersWorld(wm, 0, bytes);
  size_t allocs = 0;
  for (int i = 0; i < 24; ++i) {
    // Sizes changing for the first 12 frames (the bytes must follow), then the steady 50 markers: no allocation there.
    const MocapFrame f = frame(i < 12 && i % 3 ? 7 + i : 50, 5000 * i);
    const int64_t seq = 100 + i;
    const size_t before = allocationCount();
    placeMarkers(f, p, 10.0, wm);
    encodeMarkersWorld(wm, seq, bytes);
    if (i > 12) allocs += allocationCount() - before;
    EXPECT_EQ(bytes, encode(toLcm(placeMarkers(f, p, 10.0), seq))) << i;
  }
  EXPECT_EQ(allocs, 0u);
  // A marker beyond the range is placed not visible, as before.
  MocapFrame far = frame(3, 0);
  far.markers[1].p_m = {20.0, 0.0, 0.0};
  placeMarkers(far, p, 10.0, wm);
  EXPECT_FALSE(wm.markers[1].visible);
  EXPECT_TRUE(wm.markers[1].p_m.hasNaN());
  EXPECT_TRUE(wm.markers[0].visible);
}

// The view form of next(): the same events as the copying form, pointing into the reader (no copy).
TEST(HotPath, TheViewOfAnEventIsTheCopiedEvent) {
  const std::string p = tempPath();
  {
    LogWriter w(p, plain());
    for (int i = 0; i < 500; ++i) w.write(7 * i, "CH" + std::to_string(i % 3), std::vector<uint8_t>(3000, uint8_t(i)));
  }
  LogReader a(p), b(p);
  LogEvent ev;
  LogEventView v;
  int n = 0;
  while (a.next(ev)) {
    ASSERT_TRUE(b.next(v));
    EXPECT_EQ(v.channel, ev.channel);
    ASSERT_EQ(v.size, ev.data.size());
    EXPECT_TRUE(std::equal(ev.data.begin(), ev.data.end(), v.data));
    EXPECT_EQ(v.timestamp_us, ev.timestamp_us);
    EXPECT_EQ(v.event_number, ev.event_number);
    EXPECT_EQ(v.offset, ev.offset);
    ++n;
  }
  EXPECT_FALSE(b.next(v));
  EXPECT_EQ(n, 500);
  EXPECT_EQ(b.position(), a.position());
  std::remove(p.c_str());
}
