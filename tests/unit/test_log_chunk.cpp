// Log chunks (files/log_chunk.hpp): a chunked log reads back as the exact events of the plain one; damage to a
// chunk is counted, says where, and loses nothing else; a failed write counts the events a chunk held.
#include "mocart/log_chunk.hpp"
#include "mocart/logio.hpp"

#include <gtest/gtest.h>

#include "log_files.hpp"

#include <cstdio>
#include <fstream>
#include <random>

using namespace mocart;
using mocart::test::slurp;
using mocart::test::spit;

namespace {

std::string tempPath() { return mocart::test::tempLogPath("chunk"); }

struct Ev {
  int64_t number, t;
  std::string channel;
  std::vector<uint8_t> data;
  bool operator==(const Ev& o) const {
    return number == o.number && t == o.t && channel == o.channel && data == o.data;
  }
};

/// A cart's streams in miniature: a 1 kHz gyro of one size with a counter and noise, 200 Hz frames of one size,
/// statuses of varying size, an empty message, timestamps that sometimes step back (a late arrival).
std::vector<Ev> session(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<Ev> v;
  for (int i = 0; i < n; ++i) {
    Ev e;
    e.t = 1'700'000'000'000'000 + i * 1000 - ((i % 97) == 0 ? 3000 : 0);
    if (i % 5 == 4) {
      e.channel = "MOCAP_POINTS";
      e.data.resize(710);
      for (size_t j = 0; j < e.data.size(); ++j) e.data[j] = static_cast<uint8_t>(j % 3 ? rng() : i);
    } else if (i % 50 == 7) {
      e.channel = "STATUS_GYRO";
      e.data.resize(20 + rng() % 200, static_cast<uint8_t>(i));
    } else if (i % 333 == 1) {
      e.channel = "EMPTY";
    } else {
      e.channel = "GYRO";
      e.data.assign(69, 0);
      e.data[8] = static_cast<uint8_t>(i >> 8);
      e.data[9] = static_cast<uint8_t>(i);
      for (int j = 40; j < 48; ++j) e.data[static_cast<size_t>(j)] = static_cast<uint8_t>(rng());
    }
    v.push_back(std::move(e));
  }
  return v;
}

std::string write(const std::vector<Ev>& evs, bool chunks) {
  const std::string p = tempPath();
  LogWriter::Options o;
  o.chunks = chunks;
  LogWriter w(p, o);
  w.write(evs.front().t, "LOG_METADATA", std::vector<uint8_t>{1, 2});
  for (const Ev& e : evs) w.write(e.t, e.channel, e.data);
  EXPECT_TRUE(w.close());
  return p;
}

std::vector<Ev> read(const std::string& p, LogReadStats* stats = nullptr, LogReader::Options o = {}) {
  LogReader r(p, o);
  std::vector<Ev> v;
  LogEvent ev;
  while (r.next(ev)) v.push_back({ev.event_number, ev.timestamp_us, ev.channel, ev.data});
  if (stats) *stats = r.stats();
  return v;
}

}  // namespace

TEST(LogChunk, AChunkedLogReadsBackAsThePlainOnesExactEvents) {
  const auto evs = session(20000, 1);
  const std::string plain = write(evs, false), chunked = write(evs, true);
  LogReadStats s;
  const auto a = read(plain), b = read(chunked, &s);
  ASSERT_EQ(a.size(), evs.size() + 1);
  EXPECT_TRUE(a == b);
  EXPECT_EQ(a.front().channel, "LOG_METADATA");
  // 20,000 events at 1 kHz: 20 s of log time, one chunk a second or 256 KiB (~26 chunks here, a bound of 40).
  EXPECT_GE(s.chunks, 20);
  EXPECT_LE(s.chunks, 40);
  EXPECT_EQ(s.chunked_events, 20000);
  EXPECT_EQ(s.bad_chunks, 0);
  EXPECT_EQ(s.chunk_plain_bytes + 28 + 12 + 2, static_cast<int64_t>(slurp(plain).size()));
  // The gyro's counter and constant bytes pack; the frames' noise (two bytes in three) does not: measured 0.38 of
  // the plain size; 0.5 is the bound.
  EXPECT_LT(static_cast<double>(slurp(chunked).size()), 0.5 * static_cast<double>(slurp(plain).size()));
  // The first event (LOG_METADATA) is never packed: a reader that does not unpack finds it first.
  LogReader::Options raw;
  raw.unpack_chunks = false;
  const auto c = read(chunked, nullptr, raw);
  EXPECT_EQ(c.front().channel, "LOG_METADATA");
  EXPECT_EQ(c.at(1).channel, kLogChunkChannel);
  EXPECT_EQ(static_cast<int64_t>(c.size()), 1 + s.chunks);
  std::remove(plain.c_str());
  std::remove(chunked.c_str());
}

TEST(LogChunk, AChannelFilterGivesExactlyTheWantedEventsOfEitherForm) {
  const auto evs = session(20000, 3);
  const std::string plain = write(evs, false), chunked = write(evs, true);
  LogReader::Options only;
  only.channels = [](std::string_view ch) { return ch == "MOCAP_POINTS" || ch == "EMPTY"; };
  std::vector<Ev> want;
  for (const Ev& e : read(plain)) {
    if (only.channels(e.channel)) want.push_back(e);
  }
  ASSERT_EQ(want.size(), 4000u + 48u);  // every 5th event a frame, and the 48 empty messages
  LogReadStats s, sp;
  EXPECT_TRUE(read(chunked, &s, only) == want);
  EXPECT_TRUE(read(plain, &sp, only) == want);
  // The events given are counted; the chunks' own counts are of every event they hold.
  EXPECT_EQ(s.events, static_cast<int64_t>(want.size()));
  EXPECT_EQ(sp.events, static_cast<int64_t>(want.size()));
  EXPECT_EQ(s.chunked_events, 20000);
  EXPECT_EQ(s.chunk_plain_bytes + 28 + 12 + 2, static_cast<int64_t>(slurp(plain).size()));
  EXPECT_EQ(s.bad_chunks, 0);
  std::remove(plain.c_str());
  std::remove(chunked.c_str());
}

TEST(LogChunk, PackAndUnpackKeepEveryFieldOfEveryEvent) {
  // Events of one channel in a chunk of their own, of one size and several; numbers that skip; a single event.
  chunk::Packer pk;
  chunk::Unpacker up;
  std::vector<uint8_t> msg;
  std::string why;
  for (const int n : {1, 2, 3, 300}) {
    std::vector<Ev> in;
    for (int i = 0; i < n; ++i) {
      Ev e{1000 + 3 * i, -5 + 7 * i * (i % 2 ? -1 : 1), i % 3 ? "A" : "BB", std::vector<uint8_t>(i % 3 ? 5 : 9, 0)};
      for (auto& b : e.data) b = static_cast<uint8_t>(i * 31 + b);
      pk.add(e.number, e.t, e.channel, e.data.data(), e.data.size());
      in.push_back(e);
    }
    pk.pack(msg);
    EXPECT_EQ(pk.events(), 0u);
    ASSERT_TRUE(up.unpack(msg.data(), msg.size(), why)) << why;
    ASSERT_EQ(up.size(), in.size());
    for (size_t i = 0; i < in.size(); ++i) {
      const chunk::Event& e = up[i];
      EXPECT_EQ((Ev{e.event_number, e.timestamp_us, std::string(e.channel), {e.data, e.data + e.size}}), in[i]) << i;
    }
  }
}

TEST(LogChunk, ADamagedChunkIsCountedAndSaysWhereAndTheRestIsRead) {
  const auto evs = session(5000, 2);
  const std::string p = write(evs, true);
  LogReader::Options raw;
  raw.unpack_chunks = false;
  std::vector<int64_t> offsets;
  {
    LogReader r(p, raw);
    LogEvent ev;
    while (r.next(ev)) {
      if (ev.channel == kLogChunkChannel) offsets.push_back(ev.offset);
    }
  }
  ASSERT_GE(offsets.size(), 3u);
  // One byte of the second chunk's packed body flipped: its CRC (or its LZ4 block) fails.
  auto bytes = slurp(p);
  bytes[static_cast<size_t>((offsets[1] + offsets[2]) / 2)] ^= 0x40;
  spit(p, bytes);
  LogReadStats s;
  LogReader r(p);
  std::vector<Ev> got;
  LogEvent ev;
  while (r.next(ev)) got.push_back({ev.event_number, ev.timestamp_us, ev.channel, ev.data});
  s = r.stats();
  EXPECT_EQ(s.bad_chunks, 1);
  EXPECT_EQ(s.first_bad_chunk_at, offsets[1]);
  EXPECT_GT(s.bad_chunk_events, 0);
  EXPECT_EQ(static_cast<int64_t>(got.size()) + s.bad_chunk_events, static_cast<int64_t>(evs.size()) + 1);
  EXPECT_NE(r.damageReport().find("damaged log chunk"), std::string::npos) << r.damageReport();
  EXPECT_NE(r.damageReport().find("byte " + std::to_string(offsets[1])), std::string::npos) << r.damageReport();
  // The events after the damaged chunk are all there, in order.
  EXPECT_EQ(got.back(), (Ev{static_cast<int64_t>(evs.size()), evs.back().t, evs.back().channel, evs.back().data}));
  std::remove(p.c_str());
}

TEST(LogChunk, ATruncatedChunkedLogReadsUpToTheDamage) {
  const auto evs = session(5000, 3);
  const std::string p = write(evs, true);
  auto bytes = slurp(p);
  bytes.resize(bytes.size() - 100);
  spit(p, bytes);
  LogReader r(p);
  LogEvent ev;
  int64_t n = 0;
  while (r.next(ev)) ++n;
  EXPECT_TRUE(r.stats().truncated);
  EXPECT_GT(n, 1000);
  EXPECT_LT(n, static_cast<int64_t>(evs.size()));
  EXPECT_NE(r.damageReport().find("truncated"), std::string::npos);
  std::remove(p.c_str());
}

TEST(LogChunk, AFailedWriteCountsTheEventsTheChunkHeld) {
  LogWriter w("/dev/full");
  const std::vector<uint8_t> d(100, 1);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(w.append(i, "A", d.data(), d.size(), i % 2 == 0));  // in the open chunk
  EXPECT_EQ(w.lostEvents(), 0);
  EXPECT_FALSE(w.flush());
  EXPECT_EQ(w.lostEvents(), 10);
  EXPECT_EQ(w.lostTagged(), 5);
  EXPECT_EQ(w.events(), 10);
}

TEST(LogChunk, AChunkClosesAtItsSpanAndItsSizeAndBeforeAPlainChannel) {
  const std::string p = tempPath();
  {
    LogWriter::Options o;
    o.chunk_span_us = 1000;
    o.chunk_bytes = 4096;
    LogWriter w(p, o);
    const std::vector<uint8_t> d(100, 1);
    for (int i = 0; i < 3; ++i) w.write(i * 400, "A", d);  // 0, 400, 800 us: one chunk
    w.write(1200, "A", d);                                 // 1200 us from the first: a new chunk
    w.write(1300, "LOG_SOURCE", d);                        // plain, after that chunk closed
    for (int i = 0; i < 60; ++i) w.write(1400, "A", d);    // 128 B a plain event: 32 to a chunk of 4096 B
    w.write(1500, "BIG", std::vector<uint8_t>(5000, 3));   // larger than a chunk: as it is, after the open one
    w.write(1600, "A", d);
  }
  LogReader::Options raw;
  raw.unpack_chunks = false;
  LogReader r(p, raw);
  LogEvent ev;
  std::vector<std::string> seen;
  while (r.next(ev)) seen.push_back(ev.channel);
  EXPECT_EQ(seen, (std::vector<std::string>{kLogChunkChannel, kLogChunkChannel, "LOG_SOURCE", kLogChunkChannel,
                                            kLogChunkChannel, "BIG", kLogChunkChannel}));
  std::remove(p.c_str());
}

TEST(LogChunk, ChunksPackedOnTheBackgroundThreadAreTheCallersBytesAndAFailureCountsTheirEvents) {
  const auto evs = session(30000, 4);
  const std::string a = tempPath(), b = tempPath();
  {
    LogWriter::Options fg, bg;
    fg.buffer_bytes = bg.buffer_bytes = 64 * 1024;  // several buffers in flight, several chunks in each
    fg.chunk_bytes = bg.chunk_bytes = 16 * 1024;
    bg.background = true;
    LogWriter w(a, fg), v(b, bg);
    for (size_t i = 0; i < evs.size(); ++i) {
      const Ev& e = evs[i];
      if (i == 100) {  // a plain event between chunks, in its place
        w.write(e.t, "LOG_SOURCE", e.data);
        v.write(e.t, "LOG_SOURCE", e.data);
      }
      w.write(e.t, e.channel, e.data);
      v.write(e.t, e.channel, e.data);
      if (i % 7000 == 0) {  // a flush closes the open chunk on both
        EXPECT_TRUE(v.flush());
        EXPECT_TRUE(w.flush());
      }
    }
  }
  EXPECT_EQ(slurp(a), slurp(b));
  EXPECT_EQ(read(b).size(), evs.size() + 1);
  std::remove(a.c_str());
  std::remove(b.c_str());
  LogWriter::Options bg;
  bg.background = true;
  LogWriter w("/dev/full", bg);
  const std::vector<uint8_t> d(100, 1);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(w.append(i, "A", d.data(), d.size(), i % 2 == 0));
  EXPECT_TRUE(w.flush());   // handed to the thread
  EXPECT_FALSE(w.close());  // its failure
  EXPECT_EQ(w.lostEvents(), 10);
  EXPECT_EQ(w.lostTagged(), 5);
}
