// mocart-loginfo's library: counts, sequence gaps, damage, foreign channels and losses between recordings, on logs
// written from a real simulated session.
#include "test_tools_util.hpp"

#include "mocart/channels.hpp"
#include "mocart/process.hpp"
#include "mocart/seq.hpp"
#include "mocart/tools/loginfo.hpp"

#include <gtest/gtest.h>

#include <fstream>

using namespace mocart;
namespace li = mocart::tools::loginfo;

namespace {
int64_t seqOf(const SimEvent& e) { return messageSeq(e.bytes.data(), e.bytes.size()); }
}  // namespace

TEST(ToolsLoginfo, CountsEveryChannelOfACleanLog) {
  test::TempDir dir;
  const auto events = test::simulated("straight_20m", 2);
  test::writeLog(dir.file("a.lcmlog"), events);
  const li::Report r = li::summarize({dir.file("a.lcmlog")});
  const auto expected = test::countPerChannel(events);
  ASSERT_EQ(r.channels.size(), expected.size());
  for (const auto& [ch, n] : expected) EXPECT_EQ(r.channels.at(ch).events, n) << ch;
  EXPECT_EQ(r.events, static_cast<int64_t>(events.size()));
  EXPECT_EQ(r.seq_gaps, 0);
  EXPECT_EQ(r.unknown_events, 0);
  EXPECT_EQ(r.recordings.size(), 1u);
  EXPECT_TRUE(r.files[0].damage.empty());
  EXPECT_EQ(r.channels.at(channels::kSessionInfo).last_seq, -1);  // session_info_t carries no seq
  EXPECT_GE(r.channels.at(channels::kGyro).first_seq, 0);
}

TEST(ToolsLoginfo, RemovedMessagesAreSequenceGapsAndForeignChannelsAreCounted) {
  test::TempDir dir;
  const auto events = test::simulated("straight_20m", 2);
  constexpr int64_t kRemoved = 10;  // GYRO seq 100..109
  constexpr int64_t kForeign = 3;
  LogWriter w(dir.file("gap.lcmlog"));
  for (const auto& e : events) {
    const int64_t s = seqOf(e);
    if (e.channel == channels::kGyro && s >= 100 && s < 100 + kRemoved) continue;
    w.write(e.utime, e.channel, e.bytes);
  }
  for (int i = 0; i < kForeign; ++i) w.write(events.back().utime + i, "MAEBOT_ENCODERS", std::vector<uint8_t>(4, 1));
  w.close();
  const li::Report r = li::summarize({dir.file("gap.lcmlog")});
  EXPECT_EQ(r.channels.at(channels::kGyro).seq_gaps, kRemoved);
  EXPECT_EQ(r.channels.at(channels::kEncoders).seq_gaps, 0);
  EXPECT_EQ(r.seq_gaps, kRemoved);
  EXPECT_EQ(r.unknown_events, kForeign);
  EXPECT_EQ(r.channels.at("MAEBOT_ENCODERS").last_seq, -1);
  const std::string text = li::render(r);
  EXPECT_NE(text.find("seq gaps (messages lost before the log): 10\n"), std::string::npos) << text;
  EXPECT_NE(text.find("unknown-channel events: 3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("(not a mocart channel: skipped)"), std::string::npos) << text;
}

TEST(ToolsLoginfo, ATruncatedLogIsReportedAsDamaged) {
  test::TempDir dir;
  const auto events = test::simulated("straight_20m", 2);
  test::writeLog(dir.file("full.lcmlog"), events);
  const auto size = std::filesystem::file_size(dir.file("full.lcmlog"));
  std::filesystem::copy_file(dir.file("full.lcmlog"), dir.file("cut.lcmlog"));
  std::filesystem::resize_file(dir.file("cut.lcmlog"), size / 2);
  const li::Report r = li::summarize({dir.file("cut.lcmlog")});
  EXPECT_GT(r.events, 0);
  EXPECT_LT(r.events, static_cast<int64_t>(events.size()));
  EXPECT_EQ(r.seq_gaps, 0);  // a cut tail loses no message in the middle
  EXPECT_NE(r.files[0].damage.find("truncated"), std::string::npos) << r.files[0].damage;
  EXPECT_NE(li::render(r).find("DAMAGE: truncated"), std::string::npos);
}

TEST(ToolsLoginfo, LossesBetweenTwoLogsComeFromTheSequenceNumbers) {
  test::TempDir dir;
  const auto events = test::simulated("straight_20m", 2);
  constexpr int64_t kLostGyro = 25;  // the first 25 GYRO messages after the split are in neither log
  const size_t half = events.size() / 2;
  LogWriter a(dir.file("a.lcmlog")), b(dir.file("b.lcmlog"));
  int64_t skipped = 0;
  for (size_t i = 0; i < events.size(); ++i) {
    const auto& e = events[i];
    if (i < half) {
      a.write(e.utime, e.channel, e.bytes);
    } else if (e.channel == channels::kGyro && skipped < kLostGyro) {
      ++skipped;
    } else {
      b.write(e.utime, e.channel, e.bytes);
    }
  }
  a.close();
  b.close();
  // Given in the wrong order: logs without metadata are ordered by their first event.
  const li::Report r = li::summarize({dir.file("b.lcmlog"), dir.file("a.lcmlog")});
  ASSERT_EQ(r.recordings.size(), 2u);
  EXPECT_EQ(r.files[0].path, dir.file("a.lcmlog"));
  EXPECT_EQ(r.lost_between, kLostGyro);
  ASSERT_EQ(r.between.size(), 1u);
  ASSERT_EQ(r.between[0].losses.size(), 1u);
  EXPECT_EQ(r.between[0].losses[0].channel, channels::kGyro);
  EXPECT_EQ(r.between[0].losses[0].to_seq - r.between[0].losses[0].from_seq + 1, kLostGyro);
  EXPECT_EQ(r.seq_gaps, 0);  // inside each log nothing is missing
  EXPECT_NE(li::render(r).find("lost between recordings: 25\n"), std::string::npos);
}

TEST(ToolsLoginfo, AMissingLogIsAnInputError) {
  test::TempDir dir;
  EXPECT_THROW(li::summarize({dir.file("none.lcmlog")}), InputError);
}
