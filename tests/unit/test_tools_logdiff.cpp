// mocart-logdiff's library: identical logs, removed messages (by position and by sequence number), a changed byte.
#include "test_tools_util.hpp"

#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/seq.hpp"
#include "mocart/tools/logdiff.hpp"

#include <gtest/gtest.h>

using namespace mocart;
namespace ld = mocart::tools::logdiff;

namespace {
constexpr int64_t kRemoved = 7;  // MOCAP_POINTS messages removed from B: seq 40..46
struct Logs {
  test::TempDir dir;
  std::string a = dir.file("a.lcmlog"), b = dir.file("b.lcmlog");
  Logs(bool remove, int64_t flip_gyro_seq = -1) {
    const auto events = test::simulated("straight_20m", 2);
    test::writeLog(a, events);
    LogWriter w(b);
    for (auto e : events) {
      const int64_t s = messageSeq(e.bytes.data(), e.bytes.size());
      if (remove && e.channel == channels::kMocapPoints && s >= 40 && s < 40 + kRemoved) continue;
      if (e.channel == channels::kGyro && s == flip_gyro_seq) e.bytes.back() ^= 0x01;
      w.write(e.utime, e.channel, e.bytes);
    }
    w.close();
  }
};
}  // namespace

TEST(ToolsLogdiff, IdenticalLogsAreTheSame) {
  Logs l(false);
  const ld::Verdict v = ld::compareLogs(l.a, l.b, {});
  EXPECT_TRUE(v.same);
  EXPECT_EQ(v.differ, 0);
  EXPECT_EQ(v.channels.size(), 6u);  // SESSION_INFO, GROUND_TRUTH, GYRO, ENCODERS, MOCAP_LAYOUT, MOCAP_POINTS
}

TEST(ToolsLogdiff, RemovedMessagesDifferByPositionAndAreCountedBySequence) {
  Logs l(true);
  ld::Options pos;
  pos.channels = "MOCAP_POINTS|GYRO";
  const ld::Verdict v = ld::compareLogs(l.a, l.b, pos);
  EXPECT_FALSE(v.same);
  ASSERT_EQ(v.channels.size(), 2u);
  EXPECT_TRUE(v.channels[0].same());  // GYRO
  EXPECT_EQ(v.channels[1].channel, channels::kMocapPoints);
  EXPECT_EQ(v.channels[1].in_a - v.channels[1].in_b, kRemoved);
  EXPECT_EQ(v.channels[1].first_diff, 40);  // MOCAP_POINTS seq starts at 0: message 40 is the first one removed

  ld::Options seq = pos;
  seq.by_seq = true;
  seq.max_missing = kRemoved;
  const ld::Verdict s = ld::compareLogs(l.a, l.b, seq);
  EXPECT_TRUE(s.same);
  EXPECT_EQ(s.missing, kRemoved);
  EXPECT_EQ(s.differ, 0);
  EXPECT_EQ(s.only_in_b, 0);
  seq.max_missing = kRemoved - 1;
  EXPECT_FALSE(ld::compareLogs(l.a, l.b, seq).same);
  // B against A: the messages A lacks are "in B only", which --max-missing never allows.
  EXPECT_EQ(ld::compareLogs(l.b, l.a, seq).only_in_b, kRemoved);
}

TEST(ToolsLogdiff, AChangedByteIsFoundBySequenceNumber) {
  constexpr int64_t kFlipped = 123;
  Logs l(false, kFlipped);
  ld::Options o;
  o.by_seq = true;
  const ld::Verdict v = ld::compareLogs(l.a, l.b, o);
  EXPECT_FALSE(v.same);
  // Exactly one: SESSION_INFO carries no sequence number and is compared by position (it once matched every
  // SESSION_INFO of B against the last one of A).
  EXPECT_EQ(v.differ, 1);
  EXPECT_EQ(v.missing, 0);
  for (const auto& c : v.channels) {
    if (c.channel == channels::kGyro) {
      EXPECT_EQ(c.differing_seqs, std::vector<int64_t>{kFlipped});
    }
  }
}

TEST(ToolsLogdiff, ABadRegexIsAConfigError) {
  Logs l(false);
  ld::Options o;
  o.channels = "CART_POSE_(";
  EXPECT_THROW(ld::compareLogs(l.a, l.b, o), ConfigError);
}
