// The consistent chain of a numbered stream (io/include/mocart/io/stream_chain.hpp) on hand-made streams: what is the
// stream, what is junk (corrupt numbers, stale copies, wild stamps and counters), and what is a loss, a restart, a
// renumbering or a time jump; nothing overflows.
#include "mocart/io/stream_chain.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace {

using mocart::io::ChainConfig;
using mocart::io::ChainItem;
using mocart::io::classify;
using mocart::io::Junk;
using mocart::io::Link;
using mocart::io::StreamChain;
using mocart::io::Tally;

constexpr int64_t kT0 = 1'700'000'000'000'000;  // us since the epoch
constexpr int64_t kPeriodUs = 10'000;           // 100 Hz
constexpr int64_t kLatencyUs = 500;             // receive time - stamp
constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
constexpr int64_t kMin = std::numeric_limits<int64_t>::min();

/// Message k of a clean 100 Hz stream numbered from first_seq.
ChainItem msg(int64_t k, int64_t first_seq = 0) {
  ChainItem m;
  m.seq = first_seq + k;
  m.stamp_us = kT0 + k * kPeriodUs;
  m.recv_us = m.stamp_us + kLatencyUs;
  m.v = {static_cast<double>(1000 + k), 0.0, 0.0};  // a frame number
  return m;
}

/// A copy of m received when `at` was (the fuzzer's stale replay: its own numbers, another time).
ChainItem copyAt(ChainItem m, const ChainItem& at) {
  m.recv_us = at.recv_us;
  return m;
}

int64_t junkOf(const StreamChain& c, Junk j) { return c.stats().junk[static_cast<size_t>(j)].n; }

TEST(StreamChain, ACleanStreamIsAllGood) {
  constexpr int64_t kN = 1000;
  StreamChain c;
  for (int64_t k = 0; k < kN; ++k) c.push(msg(k));
  c.finish();
  EXPECT_EQ(c.stats().good, kN);
  EXPECT_EQ(c.stats().junkTotal(), 0);
  EXPECT_EQ(c.stats().gaps, 0);
  EXPECT_EQ(c.stats().lost, 0);
  EXPECT_EQ(c.stats().first.seq, 0);
  EXPECT_EQ(c.stats().last.seq, kN - 1);
  for (size_t k = 0; k < c.size(); ++k) EXPECT_TRUE(c.good(k)) << k;
}

TEST(StreamChain, ACorruptSeqThatJumpsAndDoesNotContinueIsJunkNotAGap) {
  // seq 10^18 (a bit flip high up), seq + 1024 (one low down), INT64_MAX, INT64_MIN, -1: each once, in place of
  // nothing (extra copies between the stream's messages).
  constexpr int64_t kN = 200;
  const std::vector<int64_t> wild{1'000'000'000'000'000'000, 50 + 1024, kMax, kMin, -1};
  StreamChain c;
  int64_t inserted = 0;
  for (int64_t k = 0; k < kN; ++k) {
    c.push(msg(k));
    if (k % 40 == 20) {
      ChainItem w = msg(k + 1);
      w.seq = wild[static_cast<size_t>(inserted++)];
      c.push(w);
    }
  }
  c.finish();
  EXPECT_EQ(inserted, 5);
  EXPECT_EQ(c.stats().good, kN);
  EXPECT_EQ(c.stats().junkTotal(), 5);
  EXPECT_EQ(junkOf(c, Junk::kSeq), 5);
  EXPECT_EQ(c.stats().gaps, 0);
  EXPECT_EQ(c.stats().lost, 0);  // not 10^18, not 1023: no message is missing
  EXPECT_EQ(c.stats().seq_back + c.stats().seq_jumps + c.stats().time_jumps, 0);
}

TEST(StreamChain, AMissingStretchIsAGapOfItsMessages) {
  constexpr int64_t kLost = 10;  // seq 50..59 never came
  StreamChain c;
  for (int64_t k = 0; k < 100; ++k) {
    if (k < 50 || k >= 50 + kLost) c.push(msg(k));
  }
  c.finish();
  EXPECT_EQ(c.stats().good, 100 - kLost);
  EXPECT_EQ(c.stats().junkTotal(), 0);
  EXPECT_EQ(c.stats().gaps, 1);
  EXPECT_EQ(c.stats().lost, kLost);
}

TEST(StreamChain, ARestartedPublisherIsASeqBackAndTheChainGoesOnFromIt) {
  StreamChain c;
  for (int64_t k = 0; k < 50; ++k) c.push(msg(k));
  for (int64_t k = 0; k < 50; ++k) {
    ChainItem m = msg(60 + k);  // 0.1 s later, numbered from 0 again
    m.seq = k;
    m.v[0] = static_cast<double>(k);
    c.push(m);
  }
  c.finish();
  EXPECT_EQ(c.stats().good, 100);
  EXPECT_EQ(c.stats().junkTotal(), 0);
  EXPECT_EQ(c.stats().seq_back, 1);
  EXPECT_EQ(c.stats().last.seq, 49);
}

TEST(StreamChain, ARenumberingFarAheadIsASeqJumpWithNoLossesCounted) {
  constexpr int64_t kFar = 1'000'000'000'000;
  StreamChain c;
  for (int64_t k = 0; k < 50; ++k) c.push(msg(k));
  for (int64_t k = 50; k < 100; ++k) c.push(msg(k, kFar));
  c.finish();
  EXPECT_EQ(c.stats().good, 100);
  EXPECT_EQ(c.stats().seq_jumps, 1);
  EXPECT_EQ(c.stats().lost, 0);
}

TEST(StreamChain, StampsThatJumpWhileTheNumberingContinuesAreATimeJump) {
  constexpr int64_t kHourUs = 3'600'000'000;
  StreamChain c;
  for (int64_t k = 0; k < 100; ++k) {
    ChainItem m = msg(k);
    if (k >= 50) m.stamp_us += kHourUs;  // the publisher's clock stepped; the log's did not
    c.push(m);
  }
  c.finish();
  EXPECT_EQ(c.stats().good, 100);
  EXPECT_EQ(c.stats().time_jumps, 1);
  // Stamps and receive times that jump together are a pause: nothing missing, nothing jumped.
  StreamChain paused;
  for (int64_t k = 0; k < 100; ++k) {
    ChainItem m = msg(k);
    if (k >= 50) m.stamp_us += kHourUs, m.recv_us += kHourUs;
    paused.push(m);
  }
  paused.finish();
  EXPECT_EQ(paused.stats().good, 100);
  EXPECT_EQ(paused.stats().time_jumps + paused.stats().gaps, 0);
}

TEST(StreamChain, StaleAndFutureCopiesBetweenTheMessagesAreJunk) {
  // After each message: a copy of one 50 back and one 7 ahead, received then (the fuzzer's replays).
  constexpr int64_t kN = 500;
  StreamChain c;
  int64_t copies = 0;
  for (int64_t k = 0; k < kN; ++k) {
    c.push(msg(k));
    if (k >= 50) c.push(copyAt(msg(k - 50), msg(k))), ++copies;
    if (k + 7 < kN) c.push(copyAt(msg(k + 7), msg(k))), ++copies;
  }
  c.finish();
  EXPECT_EQ(copies, 450 + 493);
  EXPECT_EQ(c.stats().good, kN);
  EXPECT_EQ(c.stats().junkTotal(), copies);
  EXPECT_EQ(c.stats().gaps, 0);
  EXPECT_EQ(c.stats().seq_back, 0);
}

TEST(StreamChain, ACopyOfTheNextMessageWithAWildStampOrCounterIsJunkAndTheRealOneIsKept) {
  StreamChain c;
  for (int64_t k = 0; k < 100; ++k) {
    if (k == 30) {
      ChainItem w = msg(k);
      w.stamp_us = 0;  // utime set to 0
      c.push(copyAt(w, msg(k - 1)));
    }
    if (k == 60) {
      ChainItem w = msg(k);
      w.v[0] = static_cast<double>(kMax);  // frame number set to INT64_MAX
      c.push(copyAt(w, msg(k - 1)));
    }
    c.push(msg(k));
  }
  c.finish();
  // Pushed: 0..29 (index = k), the stamp copy (30), 30..59 (31..60), the frame copy (61), 60..99 (62..101).
  EXPECT_FALSE(c.good(30));
  EXPECT_TRUE(c.good(31));
  // Without a counter the wild frame number is not seen, but the copy's stamp moved less like its receive time than
  // the message's (it came 10 ms early): the message is kept.
  EXPECT_FALSE(c.good(61));
  EXPECT_TRUE(c.good(62));
  EXPECT_EQ(c.stats().good, 100);
  StreamChain framed([] {
    ChainConfig f;
    f.counters = 1;
    f.counter[0] = {true, 10000.0, 100.0};
    return f;
  }());
  for (int64_t k = 0; k < 100; ++k) {
    if (k == 30) {
      ChainItem w = msg(k);
      w.stamp_us = 0;
      framed.push(copyAt(w, msg(k - 1)));
    }
    if (k == 60) {
      ChainItem w = msg(k);
      w.v[0] = static_cast<double>(kMax);
      framed.push(copyAt(w, msg(k - 1)));
    }
    framed.push(msg(k));
  }
  framed.finish();
  EXPECT_EQ(framed.stats().good, 100);
  EXPECT_FALSE(framed.good(61));
  EXPECT_TRUE(framed.good(62));
  EXPECT_EQ(junkOf(framed, Junk::kStamp), 1);
  EXPECT_EQ(junkOf(framed, Junk::kCounter), 1);
  EXPECT_EQ(framed.stats().time_jumps, 0);
}

TEST(StreamChain, OfTwoCopiesOfOneMessageReceivedTogetherTheOneWhoseCountersMovedLeastIsKept) {
  ChainConfig f;
  f.counters = 1;
  f.counter[0] = {true, 10000.0, 100.0};
  StreamChain c(f);
  for (int64_t k = 0; k < 100; ++k) {
    c.push(msg(k));
    if (k == 30) {
      ChainItem w = msg(k);
      w.v[0] += 50;  // frame number 50 off: within the link's slack, received with the message itself
      c.push(w);
    }
  }
  c.finish();
  // Pushed: 0..30 (index = k), the copy (31), 31..99 (32..100).
  EXPECT_TRUE(c.good(30));
  EXPECT_FALSE(c.good(31));
  EXPECT_EQ(c.stats().good, 100);
  EXPECT_EQ(c.stats().junkTotal(), 1);
}

TEST(StreamChain, ALoneWildFirstMessageDoesNotStartTheChain) {
  StreamChain c;
  ChainItem w = msg(0);
  w.seq = kMax;
  c.push(w);
  for (int64_t k = 0; k < 20; ++k) c.push(msg(k));
  c.finish();
  EXPECT_FALSE(c.good(0));
  EXPECT_EQ(c.stats().good, 20);
  EXPECT_EQ(c.stats().junkTotal(), 1);
  EXPECT_EQ(c.stats().first.seq, 0);
  EXPECT_EQ(c.stats().seq_back, 0);  // the chain starts after the junk: no numbering went back
}

TEST(StreamChain, AChannelShorterThanTheConfirmationKeepsItsLongestRun) {
  StreamChain c;
  for (int64_t k = 0; k < 3; ++k) c.push(msg(k));
  c.finish();
  EXPECT_EQ(c.stats().good, 3);
  StreamChain one;
  one.push(msg(0));
  one.finish();
  EXPECT_EQ(one.stats().good, 1);
}

TEST(StreamChain, DenseJunkOfEveryKindLeavesTheStreamWhole) {
  // Five copies per message, each of a random message of the stream with, at random, its seq, stamp or frame
  // number set to an extreme, a random bit of it flipped, or nothing changed (a replay); fixed seed.
  constexpr int64_t kN = 2000;
  constexpr int kPer = 5;
  ChainConfig f;
  f.counters = 1;
  f.counter[0] = {true, 10000.0, 100.0};
  StreamChain c(f);
  std::mt19937_64 rng(7);
  std::vector<bool> real;
  for (int64_t k = 0; k < kN; ++k) {
    c.push(msg(k));
    real.push_back(true);
    for (int j = 0; j < kPer; ++j) {
      ChainItem w = copyAt(msg(static_cast<int64_t>(rng() % kN)), msg(k));
      const uint64_t bit = uint64_t{1} << (rng() % 63);
      switch (rng() % 5) {
        case 0: w.seq = static_cast<int64_t>(static_cast<uint64_t>(w.seq) ^ bit); break;
        case 1: w.stamp_us = static_cast<int64_t>(static_cast<uint64_t>(w.stamp_us) ^ bit); break;
        case 2: w.seq = (rng() % 2) ? kMax : kMin; break;
        case 3: w.v[0] = (rng() % 2) ? 0.0 : static_cast<double>(kMax); break;
        default: break;  // a replay
      }
      c.push(w);
      real.push_back(false);
    }
  }
  c.finish();
  EXPECT_EQ(c.stats().good, kN);
  EXPECT_EQ(c.stats().junkTotal(), kN * kPer);
  EXPECT_EQ(c.stats().lost, 0);
  EXPECT_EQ(c.stats().seq_back + c.stats().seq_jumps + c.stats().time_jumps, 0);
  int64_t real_kept = 0;
  for (size_t i = 0; i < real.size(); ++i) real_kept += real[i] && c.good(i) ? 1 : 0;
  // A copy of the very next message that arrives before it takes its place (the same numbers: the same message as
  // far as the chain can tell); every other real message is kept.
  EXPECT_GE(real_kept, kN - 20);
}

TEST(StreamChain, WaitingIsBoundedAndTheOldestWaitingAreJunk) {
  ChainConfig f;
  f.max_pending = 16;
  StreamChain c(f);
  for (int64_t k = 0; k < 10; ++k) c.push(msg(k));
  for (int64_t j = 0; j < 100; ++j) {  // 100 lone wild numbers in a row
    ChainItem w = msg(10);
    w.seq = 1'000'000 + 1000 * j;
    c.push(w);
  }
  for (int64_t k = 10; k < 20; ++k) c.push(msg(k));
  c.finish();
  EXPECT_EQ(c.stats().good, 20);
  EXPECT_EQ(c.stats().junkTotal(), 100);
}

TEST(StreamChain, ClassifyNeverOverflows) {
  ChainConfig cfg;
  ChainItem a, b;
  a.seq = kMin, b.seq = kMax;
  a.stamp_us = kMin, b.stamp_us = kMax;
  a.recv_us = kMax, b.recv_us = kMin;
  EXPECT_EQ(classify(cfg, a, b), Link::kSeqJump);
  EXPECT_EQ(classify(cfg, b, a), Link::kSeqBack);
  ChainItem c = msg(0), d = msg(1);
  EXPECT_EQ(classify(cfg, c, d), Link::kPlain);
  d.stamp_us = kMax;
  EXPECT_EQ(classify(cfg, c, d), Link::kStamp);
  d.stamp_us = kMin;
  EXPECT_EQ(classify(cfg, c, d), Link::kStamp);
  // A gap of 10 missing messages in 0.11 s is plausible; 10^9 in 0.11 s is not (at most 100 kHz + 1000).
  EXPECT_EQ(classify(cfg, msg(0), msg(11)), Link::kGap);
  ChainItem far = msg(11);
  far.seq = 1'000'000'000;
  EXPECT_EQ(classify(cfg, msg(0), far), Link::kSeqJump);
}

TEST(StreamChain, ATallySaturatesAndKeepsItsFirstAndLastTime) {
  Tally t;
  t.add(int64_t{500});
  t.add(int64_t{200});
  EXPECT_EQ(t.n, 2);
  EXPECT_EQ(t.first_us, 500);
  EXPECT_EQ(t.last_us, 200);
  Tally big;
  big.n = kMax;
  big.first_us = 100;
  big.last_us = 900;
  t.add(big);
  EXPECT_EQ(t.n, kMax);
  EXPECT_EQ(t.first_us, 100);
  EXPECT_EQ(t.last_us, 900);
}

}  // namespace
