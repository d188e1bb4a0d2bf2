// mocart-loginfo's library: counts, sequence gaps, damage, foreign channels and losses between recordings, on logs
// written from a real simulated session.
#include "test_tools_util.hpp"

#include "mocart/channels.hpp"
#include "mocart/process.hpp"
#include "mocart/seq.hpp"
#include "mocart/tools/loginfo.hpp"

#include <gtest/gtest.h>

#include <filesystem>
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

namespace {
template <typename T>
std::vector<uint8_t> encoded(const T& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}
/// One file of a recorder session as mocart-record writes it: LOG_METADATA first, the bus messages, and (if
/// written >= 0) a RECORDER_SUMMARY saying the recorder wrote that many bus messages in all.
void writeRecorderFile(const std::string& path, int file_index, const std::vector<SimEvent>& bus, int64_t before,
                       int64_t written) {
  constexpr int64_t kSession = 0x1234;
  log_metadata_t meta{};
  meta.session_id = kSession;
  meta.file_index = file_index;
  meta.session_start_utime = 1700000000000000;
  meta.messages_before = before;
  meta.recorder = "mocart-record test";
  LogWriter w(path);
  w.write(bus.front().utime, channels::kLogMetadata, encoded(meta));
  for (const auto& e : bus) w.write(e.utime, e.channel, e.bytes);
  if (written >= 0) {
    recorder_status_t s{};
    s.session_id = kSession;
    s.utime = bus.back().utime;
    s.state = "stopped";
    s.received = s.written = written;
    s.num_channels = 0;
    w.write(bus.back().utime, channels::kRecorderSummary, encoded(s));
  }
  w.close();
}
}  // namespace

TEST(ToolsLoginfo, ARecordingsFilesAreOneRecordingCheckedAgainstItsSummary) {
  test::TempDir dir;
  auto events = test::simulated("straight_20m", 2);
  const std::vector<SimEvent> part1(events.begin(), events.begin() + 1000), part2(events.begin() + 1000, events.end());
  const int64_t n1 = 1000, n2 = static_cast<int64_t>(part2.size());
  writeRecorderFile(dir.file("r.lcmlog"), 0, part1, 0, -1);
  writeRecorderFile(dir.file("r.00001.lcmlog"), 1, part2, n1, n1 + n2);
  const li::Report r = li::summarize({dir.file("r.00001.lcmlog"), dir.file("r.lcmlog")});
  ASSERT_EQ(r.recordings.size(), 1u);
  const li::Recording& rec = r.recordings[0];
  EXPECT_EQ(rec.files.size(), 2u);
  EXPECT_EQ(r.files[rec.files[0]].path, dir.file("r.lcmlog"));  // ordered by file index
  EXPECT_EQ(rec.bus_events, n1 + n2);
  EXPECT_EQ(rec.own_events, 3);  // two LOG_METADATA, one RECORDER_SUMMARY
  EXPECT_EQ(rec.missing_file_index, -1);
  EXPECT_EQ(r.seq_gaps, 0);  // the split cut no sequence
  const std::string text = li::render(r);
  EXPECT_NE(text.find("check: the files hold the " + std::to_string(n1 + n2) + " bus messages the recorder wrote"),
            std::string::npos)
      << text;

  // Without its first file: the numbers no longer add up, and the missing file is said.
  const li::Report only2 = li::summarize({dir.file("r.00001.lcmlog")});
  EXPECT_EQ(only2.recordings[0].bus_events, n2);
  const std::string t2 = li::render(only2);
  EXPECT_NE(t2.find("MISSING FILE: the recording's first file(s) are not among the logs given"), std::string::npos);
  EXPECT_EQ(t2.find("MISMATCH"), std::string::npos) << t2;  // messages_before accounts for the first file
}

TEST(ToolsLoginfo, ARecordingWithoutItsMiddleFileAndSummaryIsReported) {
  test::TempDir dir;
  auto events = test::simulated("straight_20m", 2);
  const std::vector<SimEvent> a(events.begin(), events.begin() + 500), c(events.begin() + 1000, events.end());
  writeRecorderFile(dir.file("r.lcmlog"), 0, a, 0, -1);
  writeRecorderFile(dir.file("r.00002.lcmlog"), 2, c, 1000, -1);  // index 1 (events 500..999) not given
  const li::Report r = li::summarize({dir.file("r.lcmlog"), dir.file("r.00002.lcmlog")});
  ASSERT_EQ(r.recordings.size(), 1u);
  EXPECT_EQ(r.recordings[0].missing_file_index, 1);
  int64_t numbered_in_missing_file = 0;  // the messages of file 1 that carry a sequence number
  for (size_t i = 500; i < 1000; ++i) numbered_in_missing_file += seqOf(events[i]) >= 0 ? 1 : 0;
  EXPECT_GT(numbered_in_missing_file, 400);
  EXPECT_EQ(r.seq_gaps, numbered_in_missing_file);  // a gap between two files of one recording is a loss too
  const std::string text = li::render(r);
  EXPECT_NE(text.find("MISSING FILE: file index 1 of the recording is not among the logs given"), std::string::npos);
  EXPECT_NE(text.find("no closing summary: the recorder did not stop cleanly"), std::string::npos);
}

TEST(ToolsLoginfo, ProgressCoversEveryLogsBytes) {
  test::TempDir dir;
  const std::string a = dir.file("a.lcmlog"), b = dir.file("b.lcmlog");
  test::writeLog(a, test::simulated("straight_20m", 1));
  test::writeLog(b, test::simulated("straight_20m", 2));
  const int64_t total = static_cast<int64_t>(std::filesystem::file_size(a) + std::filesystem::file_size(b));
  li::Options o;
  int64_t last = -1, calls = 0;
  bool rising = true, same_total = true;
  o.on_progress = [&](int64_t done, int64_t t) {
    rising = rising && done >= last;
    same_total = same_total && t == total;
    last = done;
    ++calls;
  };
  li::summarize({a, b}, o);
  EXPECT_TRUE(rising);
  EXPECT_TRUE(same_total);
  EXPECT_EQ(last, total);  // both logs read to their ends
  EXPECT_GT(calls, 1000);  // once per event
}

// Junk between a session's messages (stale copies, a corrupt seq, truncated copies): counted per channel, never a
// gap, a seq going back or an overflow; a foreign channel of a numbered type keeps its seq accounting.
TEST(ToolsLoginfo, JunkBetweenTheMessagesIsCountedPerChannelNeverAGap) {
  test::TempDir dir;
  const auto events = test::simulated("straight_20m", 2);
  constexpr int64_t kStaleBack = 500;  // a copy of the GYRO message 500 before, received now
  constexpr int64_t kRemoved = 10;     // BENCH_ENC (ENCODERS' messages on a foreign channel): seq 100..109 left out
  std::vector<const SimEvent*> gyro;
  int64_t stale = 0, wild = 0, cut = 0;
  LogWriter w(dir.file("junk.lcmlog"));
  for (const auto& e : events) {
    w.write(e.utime, e.channel, e.bytes);
    if (e.channel == channels::kEncoders && (seqOf(e) < 100 || seqOf(e) >= 100 + kRemoved))
      w.write(e.utime, "BENCH_ENC", e.bytes);
    if (e.channel != channels::kGyro) continue;
    gyro.push_back(&e);
    if (gyro.size() > kStaleBack) w.write(e.utime, e.channel, gyro[gyro.size() - 1 - kStaleBack]->bytes), ++stale;
    std::vector<uint8_t> b = e.bytes;
    const bool max = wild % 2 == 0;  // seq = INT64_MAX, or -1 (a negative seq is junk too, not "no seq")
    for (int i = 0; i < 8; ++i) b[16 + static_cast<size_t>(i)] = i == 0 && max ? 0x7f : 0xff;
    w.write(e.utime, e.channel, b), ++wild;
    w.write(e.utime, e.channel, std::vector<uint8_t>(e.bytes.begin(), e.bytes.begin() + 20)), ++cut;
  }
  w.close();
  const li::Report r = li::summarize({dir.file("junk.lcmlog")});
  const li::Channel& g = r.channels.at(channels::kGyro);
  EXPECT_EQ(g.seq_gaps, 0);
  EXPECT_EQ(g.seq_back, 0);
  EXPECT_EQ(g.implausible.n, stale + wild);
  EXPECT_EQ(g.undecodable.n, cut);
  EXPECT_EQ(g.good, test::countPerChannel(events).at(channels::kGyro));
  EXPECT_EQ(r.channels.at("BENCH_ENC").seq_gaps, kRemoved);
  EXPECT_EQ(r.seq_gaps, kRemoved);
  EXPECT_EQ(r.implausible, stale + wild);
  EXPECT_EQ(r.undecodable, cut);
  EXPECT_EQ(li::exitCode(r), kExitFailed);
  const std::string text = li::render(r);
  EXPECT_NE(
      text.find("JUNK: GYRO: " + std::to_string(stale + wild) + " messages with implausible seq/stamps (first at "),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("JUNK: GYRO: " + std::to_string(cut) + " messages that do not decode (first at "),
            std::string::npos)
      << text;
}
