// The recorder's pieces that need no bus: the memory-capped queue and its per-channel accounting, split file
// names, the URL's receive buffer, and LogWriter's handling of a write error.
#include "mocart/logio.hpp"
#include "mocart/recorder.hpp"
#include "mocart/seq.hpp"

#include <mocart/gyro_t.hpp>

#include <gtest/gtest.h>

#include "log_files.hpp"

#include <unistd.h>
#include <cstdio>

using namespace mocart;
using mocart::test::plain;
using namespace mocart::recorder;

namespace {
QueuedMessage msg(const std::string& ch, size_t bytes, int64_t t = 0) {
  QueuedMessage m;
  m.channel = ch;
  m.recv_utime = t;
  m.data.assign(bytes, 0xAB);
  return m;
}
std::vector<uint8_t> gyro(int64_t seq) {
  gyro_t g{};
  g.utime = 1;
  g.seq = seq;
  std::vector<uint8_t> b(static_cast<size_t>(g.getEncodedSize()));
  g.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}
}  // namespace

TEST(RecorderQueue, DropsAndCountsBeyondTheCapAndNeverBlocks) {
  // Each 904-byte message on channel "A" costs 904 + 1 + 96 = 1001 bytes; the cap holds 3.
  MessageQueue q(3100);
  for (int i = 0; i < 5; ++i) q.push(msg("A", 904, i), -1);
  auto st = q.stats();
  EXPECT_EQ(st.received, 5);
  EXPECT_EQ(st.queued_messages, 3);
  EXPECT_EQ(st.queued_bytes, 3003);
  EXPECT_EQ(st.cap_drops, 2);
  EXPECT_EQ(q.channels().at("A").cap_drops, 2);
  EXPECT_EQ(q.channels().at("A").received, 5);
  // Popped but not yet written still counts against the cap; released frees it.
  std::deque<QueuedMessage> out;
  EXPECT_EQ(q.popAll(out, std::chrono::microseconds(0)), 3u);
  EXPECT_EQ(out.front().recv_utime, 0);
  EXPECT_EQ(out.back().recv_utime, 2);
  EXPECT_FALSE(q.push(msg("A", 904), -1));
  q.release(3, 3003);
  EXPECT_TRUE(q.push(msg("B", 10), -1));
  st = q.stats();
  EXPECT_EQ(st.received, 7);
  EXPECT_EQ(st.cap_drops, 3);
  EXPECT_EQ(st.queued_messages, 1);
  EXPECT_EQ(st.max_queued_bytes, 3003);
}

TEST(RecorderQueue, PopWaitsOnlyUntilTimeoutOrWake) {
  MessageQueue q(1 << 20);
  std::deque<QueuedMessage> out;
  EXPECT_EQ(q.popAll(out, std::chrono::microseconds(1000)), 0u);
  q.wake();
  EXPECT_EQ(q.popAll(out, std::chrono::microseconds(60 * 1000000LL)), 0u);  // returns at once: woken
}

TEST(RecorderQueue, SequenceGapsPerChannelOnArrival) {
  MessageQueue q(1 << 20);
  for (int64_t s : {0, 1, 2, 5, 6, 6, 9}) q.push(msg("GYRO", 10), s);
  q.push(msg("STATUS_ESTIMATOR", 10), -1);
  const auto ch = q.channels();
  EXPECT_EQ(ch.at("GYRO").seq_gaps, 2 + 2);  // 3, 4 and 7, 8
  EXPECT_EQ(ch.at("GYRO").seq_back, 1);      // 6 twice
  EXPECT_EQ(ch.at("GYRO").last_seq, 9);
  EXPECT_EQ(ch.at("STATUS_ESTIMATOR").seq_gaps, -1);  // no seq in its type
}

TEST(RecorderSeq, ReadsSeqOnlyFromTypesThatCarryIt) {
  const auto b = gyro(12345);
  EXPECT_EQ(messageSeq(b.data(), b.size()), 12345);
  std::vector<uint8_t> other(40, 0);
  EXPECT_EQ(messageSeq(other.data(), other.size()), -1);
  EXPECT_EQ(messageSeq(b.data(), 20), -1);  // too short
}

TEST(RecorderNames, SplitFilesKeepTheLcmlogExtension) {
  EXPECT_EQ(splitFileName("/d/session.lcmlog", 0), "/d/session.lcmlog");
  EXPECT_EQ(splitFileName("/d/session.lcmlog", 1), "/d/session.00001.lcmlog");
  EXPECT_EQ(splitFileName("/d/session.lcmlog", 123), "/d/session.00123.lcmlog");
  EXPECT_EQ(splitFileName("/d/raw", 2), "/d/raw.00002");
  EXPECT_EQ(splitFileName("/x.lcmlog/.lcmlog", 3), "/x.lcmlog/.lcmlog.00003");  // a bare extension is a name
}

TEST(RecorderUrl, AsksForTheReceiveBuffer) {
  EXPECT_EQ(urlWithRecvBuf("", 8388608, false), "udpm://239.255.76.67:7667?recv_buf_size=8388608");
  EXPECT_EQ(urlWithRecvBuf("udpm://239.255.76.67:7667?ttl=1", 100, false),
            "udpm://239.255.76.67:7667?ttl=1&recv_buf_size=100");
  // Without the option a larger value in the URL stays, a smaller one is raised; with it, it is replaced.
  EXPECT_EQ(urlWithRecvBuf("udpm://a:1?recv_buf_size=500&ttl=0", 100, false), "udpm://a:1?recv_buf_size=500&ttl=0");
  EXPECT_EQ(urlWithRecvBuf("udpm://a:1?recv_buf_size=50&ttl=0", 100, false), "udpm://a:1?recv_buf_size=100&ttl=0");
  EXPECT_EQ(urlWithRecvBuf("udpm://a:1?ttl=0&recv_buf_size=500", 100, true), "udpm://a:1?ttl=0&recv_buf_size=100");
  EXPECT_EQ(urlWithRecvBuf("memq://", 100, true), "memq://");
}

TEST(RecorderWriter, AWriteErrorIsCountedAndTheWriterCarriesOn) {
  LogWriter w("/dev/full", plain(4096));
  const std::vector<uint8_t> d(1000, 1);
  EXPECT_TRUE(w.append(1, "A", d.data(), d.size(), true));   // buffered
  EXPECT_TRUE(w.append(2, "A", d.data(), d.size(), false));  // buffered
  EXPECT_FALSE(w.flush());
  EXPECT_EQ(w.lostEvents(), 2);
  EXPECT_EQ(w.lostTagged(), 1);
  EXPECT_EQ(w.writeErrors(), 1);
  EXPECT_NE(w.lastError().find("No space left on device"), std::string::npos);
  EXPECT_TRUE(w.append(3, "A", d.data(), d.size(), true));
  EXPECT_FALSE(w.sync());
  EXPECT_EQ(w.lostTagged(), 2);
  EXPECT_EQ(w.fileBytes(), 0);
  EXPECT_EQ(w.events(), 3);  // event numbers were used: a reader sees the skip
  // write() (the tools' call) throws once a flush fails: an event larger than the buffer is flushed at once.
  EXPECT_THROW(w.write(4, "A", std::vector<uint8_t>(5000, 1)), std::runtime_error);
}

TEST(RecorderWriter, FlushedEventsAreOnDiskAndReadBack) {
  char name[] = "/tmp/mocart_rec_XXXXXX";
  close(mkstemp(name));
  {
    LogWriter w(name, plain(4096));
    const std::vector<uint8_t> d(3000, 7);
    for (int i = 0; i < 5; ++i) EXPECT_TRUE(w.append(i, "C", d.data(), d.size(), true));
    // 3029-byte events in a 4096-byte buffer: each append beyond the first flushed the one before.
    EXPECT_EQ(w.fileBytes(), 4 * 3029);
    EXPECT_TRUE(w.sync());
    EXPECT_EQ(w.fileBytes(), 5 * 3029);
    EXPECT_EQ(w.lostEvents(), 0);
  }
  LogReader r(name);
  LogEvent ev;
  int n = 0;
  while (r.next(ev)) EXPECT_EQ(ev.timestamp_us, n++);
  EXPECT_EQ(n, 5);
  EXPECT_EQ(r.damageReport(), "");
  std::remove(name);
}
