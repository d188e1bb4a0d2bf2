// The event-log reader and writer: round trip, damage (corrupt bytes, truncation), and a real foreign log.
#include "alloc_probe.hpp"
#include "mocart/logio.hpp"

#include <gtest/gtest.h>

#include "log_files.hpp"

#include <cstdio>
#include <fstream>
#include <map>

using namespace mocart;
using mocart::test::plain;
using mocart::test::slurp;
using mocart::test::spit;

namespace {
std::string tempPath() { return mocart::test::tempLogPath("log"); }
std::string writeThree() {
  const std::string p = tempPath();
  LogWriter w(p, plain());
  w.write(100, "A", std::vector<uint8_t>{1, 2, 3});
  w.write(200, "BB", std::vector<uint8_t>(10, 7));
  w.write(300, "A", std::vector<uint8_t>{9});
  return p;
}
}  // namespace

TEST(LogIo, RoundTrip) {
  const std::string p = writeThree();
  LogReader r(p);
  LogEvent ev;
  ASSERT_TRUE(r.next(ev));
  EXPECT_EQ(ev.channel, "A");
  EXPECT_EQ(ev.timestamp_us, 100);
  EXPECT_EQ(ev.data, (std::vector<uint8_t>{1, 2, 3}));
  EXPECT_EQ(ev.event_number, 0);
  ASSERT_TRUE(r.next(ev));
  EXPECT_EQ(ev.channel, "BB");
  ASSERT_TRUE(r.next(ev));
  EXPECT_EQ(ev.event_number, 2);
  EXPECT_FALSE(r.next(ev));
  EXPECT_FALSE(r.stats().truncated);
  EXPECT_EQ(r.damageReport(), "");
  // Sizes: each event is 28 + channel + data bytes.
  EXPECT_EQ(slurp(p).size(), 3 * 28u + 1 + 3 + 2 + 10 + 1 + 1);
  std::remove(p.c_str());
}

TEST(LogIo, PositionAndSizeForProgress) {
  const std::string p = writeThree();
  LogReader r(p);
  const int64_t size = 3 * 28 + 1 + 3 + 2 + 10 + 1 + 1;
  EXPECT_EQ(r.fileSize(), size);
  EXPECT_EQ(r.position(), 0);
  LogEvent ev;
  ASSERT_TRUE(r.next(ev));
  EXPECT_EQ(r.position(), 28 + 1 + 3);  // just past the first event
  while (r.next(ev)) {}
  EXPECT_EQ(r.position(), size);  // everything read
  std::remove(p.c_str());
}

TEST(LogIo, TruncatedTailReadsUpToTheDamageAndSaysWhere) {
  const std::string p = writeThree();
  auto b = slurp(p);
  b.resize(b.size() - 1);  // cut into the last event
  spit(p, b);
  LogReader r(p);
  LogEvent ev;
  int n = 0;
  while (r.next(ev)) ++n;
  EXPECT_EQ(n, 2);
  EXPECT_TRUE(r.stats().truncated);
  EXPECT_EQ(r.stats().truncated_at, 28 + 1 + 3 + 28 + 2 + 10);  // offset of the third event
  EXPECT_NE(r.damageReport().find("truncated"), std::string::npos);
  std::remove(p.c_str());
}

// Found by fuzzing: a 29-byte log whose header claims a 256 MiB event made the reader allocate 256 MiB.
TEST(LogIo, AClaimedEventBeyondTheEndIsATruncatedTailAndAllocatesNothing) {
  std::vector<char> b = {'\xED', '\xA1', '\xDA', '\x01', 0, 0, 0, 0, 0, 0, 0, 0,  // sync, event number 0
                         0,      0,      0,      0,      0, 0, 0, 1,              // timestamp 1 us
                         0,      0,      0,      1,                               // channel length 1
                         '\x10', 0,      0,      0,                               // data length 256 MiB
                         'A'};
  ASSERT_EQ(b.size(), 29u);
  const std::string p = tempPath();
  spit(p, b);
  mocart::test::resetLargestAllocation();
  LogReader r(p);
  LogEvent ev;
  EXPECT_FALSE(r.next(ev));
  EXPECT_LT(mocart::test::largestAllocation(), 64u * 1024);
  EXPECT_TRUE(r.stats().truncated);
  EXPECT_EQ(r.stats().truncated_at, 0);
  EXPECT_EQ(r.stats().events, 0);
  EXPECT_EQ(r.damageReport(), "truncated: the event at byte 0 is incomplete (read 0 events up to there)");
  // The same header after a good event: the good event is read, the tail reported at its offset.
  const std::string q = tempPath();
  {
    LogWriter w(q, plain());
    w.write(5, "GYRO", std::vector<uint8_t>{1, 2});
  }
  auto c = slurp(q);
  c.insert(c.end(), b.begin(), b.end());
  spit(q, c);
  LogReader r2(q);
  ASSERT_TRUE(r2.next(ev));
  EXPECT_EQ(ev.channel, "GYRO");
  EXPECT_FALSE(r2.next(ev));
  EXPECT_EQ(r2.stats().truncated_at, 28 + 4 + 2);
  std::remove(p.c_str());
  std::remove(q.c_str());
}

// Resynchronisation scans a block at a time; a sync word across two blocks, and garbage longer than a block.
TEST(LogIo, ResyncFindsTheNextEventAcrossBlockBoundaries) {
  for (size_t garbage : {size_t(65535), size_t(65536), size_t(65537), size_t(3 * 65536 + 17)}) {
    const std::string p = tempPath();
    {
      LogWriter w(p, plain());
      w.write(1, "A", std::vector<uint8_t>{1});
    }
    auto b = slurp(p);
    b.insert(b.end(), garbage, '\x55');
    {
      const std::string q = tempPath();
      LogWriter w(q, plain());
      w.write(2, "B", std::vector<uint8_t>{2, 3});
      w.close();
      const auto c = slurp(q);
      b.insert(b.end(), c.begin(), c.end());
      std::remove(q.c_str());
    }
    spit(p, b);
    LogReader r(p);
    LogEvent ev;
    std::vector<std::string> ch;
    while (r.next(ev)) ch.push_back(ev.channel);
    EXPECT_EQ(ch, (std::vector<std::string>{"A", "B"})) << garbage;
    EXPECT_EQ(r.stats().resyncs, 1) << garbage;
    EXPECT_EQ(r.stats().skipped_bytes, static_cast<int64_t>(garbage)) << garbage;
    EXPECT_FALSE(r.stats().truncated);
    std::remove(p.c_str());
  }
}

TEST(LogIo, GarbageToTheEndIsSkippedUpToTheLastThreeBytes) {
  const std::string p = tempPath();
  {
    LogWriter w(p, plain());
    w.write(1, "A", std::vector<uint8_t>{1});
  }
  auto b = slurp(p);
  b.insert(b.end(), 100000, '\x55');
  spit(p, b);
  LogReader r(p);
  LogEvent ev;
  EXPECT_TRUE(r.next(ev));
  EXPECT_FALSE(r.next(ev));
  EXPECT_EQ(r.stats().resyncs, 1);
  EXPECT_EQ(r.stats().skipped_bytes, 100000 - 3);
  std::remove(p.c_str());
}

TEST(LogIo, CorruptBytesAreSkippedAndCounted) {
  const std::string p = writeThree();
  auto b = slurp(p);
  const size_t second = 28 + 1 + 3;  // offset of the second event
  b[second] = 0x00;                  // smash its sync word
  spit(p, b);
  LogReader r(p);
  LogEvent ev;
  std::vector<int64_t> ts;
  while (r.next(ev)) ts.push_back(ev.timestamp_us);
  // The second event is lost at its bad sync word; the reader resynchronises on the third.
  EXPECT_EQ(ts, (std::vector<int64_t>{100, 300}));
  EXPECT_EQ(r.stats().resyncs, 1);
  EXPECT_EQ(r.stats().skipped_bytes, 28 + 2 + 10);
  std::remove(p.c_str());
}

TEST(LogIo, ReadsARealLcmLoggerLogFromAnotherProject) {
  LogReader r(MOCART_TEST_DATA "/maebot2016/convex_tsnowak.log");
  LogEvent ev;
  std::map<std::string, int> n;
  while (r.next(ev)) ++n[ev.channel];
  // Counts from the data set's manifest (69 s at ~49.6 / 19.9 / 6.6 / 6.6 Hz).
  EXPECT_EQ(r.stats().events, 5714);
  EXPECT_EQ(n["MAEBOT_ENCODERS"], 3422);
  EXPECT_EQ(n["MAEBOT_IMU"], 1376);
  EXPECT_EQ(n["RPLIDAR_LASER"], 459);
  EXPECT_EQ(n["SLAM_POSE"], 457);
  EXPECT_EQ(r.damageReport(), "");
}

// Background writing (mocart-offline): the same file, byte for byte, as the caller's own writes, for events smaller
// and larger than the buffer, with flushes and syncs in between; the counters wait for the write in flight.
TEST(LogIo, BackgroundWritesGiveTheSameFileAsTheCallersOwn) {
  const std::string a = tempPath(), b = tempPath();
  LogWriter::Options bg = plain(4096, true);
  {
    LogWriter w(a, plain(4096));
    LogWriter v(b, bg);
    uint32_t x = 1;
    for (int i = 0; i < 3000; ++i) {
      x = x * 1103515245u + 12345u;
      const size_t n = (x >> 8) % (i % 97 == 0 ? 9000 : 700);  // now and then an event larger than the buffer
      const std::vector<uint8_t> d(n, static_cast<uint8_t>(x >> 24));
      const std::string ch = i % 3 ? "ENCODERS" : "MOCAP";
      w.write(i, ch, d);
      v.write(i, ch, d);
      if (i % 500 == 499) {
        ASSERT_TRUE(v.flush());
      }
      if (i == 1234) {
        ASSERT_TRUE(v.sync());
      }
      if (i % 250 == 0) {
        EXPECT_EQ(v.bytes(), w.bytes()) << i;  // what is in flight is counted as written
      }
    }
    EXPECT_TRUE(w.close());
    EXPECT_TRUE(v.close());
    EXPECT_EQ(v.fileBytes(), w.fileBytes());
    EXPECT_EQ(v.lostEvents(), 0);
    EXPECT_TRUE(v.close());  // a second close does nothing
  }
  EXPECT_GT(slurp(a).size(), 1'000'000u);
  EXPECT_EQ(slurp(a), slurp(b));
  std::remove(a.c_str());
  std::remove(b.c_str());
}

// A background write that fails is returned by the next flush (or close), once, with the events it lost counted; the
// caller's write() throws there, as it does without the thread.
TEST(LogIo, AFailedBackgroundWriteIsReturnedOnceAndItsEventsCountedAsLost) {
  {
    LogWriter w("/dev/full", plain(4096, true));
    const std::vector<uint8_t> d(1000, 1);
    EXPECT_TRUE(w.append(1, "A", d.data(), d.size(), true));
    EXPECT_TRUE(w.append(2, "A", d.data(), d.size(), false));
    EXPECT_TRUE(w.flush());  // handed to the thread: its result comes with the next flush
    EXPECT_EQ(w.lostEvents(), 2);
    EXPECT_EQ(w.lostTagged(), 1);
    EXPECT_EQ(w.writeErrors(), 1);
    EXPECT_NE(w.lastError().find("No space left on device"), std::string::npos);
    EXPECT_FALSE(w.flush());
    EXPECT_TRUE(w.flush());  // returned once
    EXPECT_TRUE(w.append(3, "A", d.data(), d.size(), true));
    EXPECT_FALSE(w.sync());  // the sync waits for its own write
    EXPECT_EQ(w.lostEvents(), 3);
    EXPECT_TRUE(w.append(4, "A", d.data(), d.size(), true));
    EXPECT_FALSE(w.close());
    EXPECT_EQ(w.lostEvents(), 4);
    EXPECT_EQ(w.fileBytes(), 0);
  }
  LogWriter w("/dev/full", plain(4096, true));
  w.write(1, "A", std::vector<uint8_t>(5000, 1));  // larger than the buffer: handed over at once
  EXPECT_THROW(w.write(2, "A", std::vector<uint8_t>(5000, 1)), std::runtime_error);
}
