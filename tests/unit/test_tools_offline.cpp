// mocart-offline's, mocart-simlog's and mocart-eval's libraries on a real simulated session: by default the output
// holds what was computed after a LOG_SOURCE naming the input, and the session reader merges the two into exactly
// what --with-inputs writes (the estimator's channels of the input replaced, others passed through and counted); simlog
// regenerates a session from its SESSION_INFO, byte for byte; eval measures the run and writes its report.
#include "test_tools_util.hpp"

#include "eval_run.hpp"
#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/io/session_reader.hpp"
#include "mocart/process.hpp"
#include "mocart/tools/loginfo.hpp"
#include "mocart/tools/offline.hpp"
#include "mocart/tools/parallel.hpp"

#include <gtest/gtest.h>
#include <mocart/cart_pose_t.hpp>
#include <mocart/log_source_t.hpp>
#include <mocart/marker_layout_t.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace mocart;
namespace off = mocart::tools::offline;
namespace sl = mocart::tools::simlog;

namespace {
std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
std::map<std::string, int64_t> countLog(const std::string& p) {
  std::map<std::string, int64_t> n;
  for (const auto& e : test::readLog(p)) ++n[e.channel];
  return n;
}
/// A straight_20m session with stale estimator outputs and a foreign channel in it, then mocart-offline's run.
struct OfflineRun {
  static constexpr int64_t kStalePoses = 4, kForeign = 6;
  test::TempDir dir;
  std::string in = dir.file("in.lcmlog"), out;
  std::map<std::string, int64_t> sim_counts;
  off::Stats stats;
  explicit OfflineRun(bool keep, bool with_inputs = true, const std::string& out_name = "out.lcmlog")
      : out(dir.file(out_name)) {
    const auto events = test::simulated("straight_20m", 2);
    sim_counts = test::countPerChannel(events);
    LogWriter w(in);
    for (const auto& e : events) w.write(e.utime, e.channel, e.bytes);
    for (int i = 0; i < kStalePoses; ++i)
      w.write(events.back().utime, channels::kCartPoseOdom, std::vector<uint8_t>(9));
    for (int i = 0; i < kForeign; ++i) w.write(events.back().utime, "FOREIGN", std::vector<uint8_t>(3));
    w.close();
    LogReader reader(in);
    std::filesystem::create_directories(std::filesystem::path(out).parent_path());
    LogWriter writer(out);
    off::Options opt;
    opt.keep_estimator_channels = keep;
    opt.with_inputs = with_inputs;
    stats = off::run(reader, writer, loadSessionConfig("").estimator, opt);
  }
};
}  // namespace

TEST(ToolsOffline, ReplacesTheEstimatorsChannelsAndPassesTheRestThrough) {
  OfflineRun r(false);
  EXPECT_EQ(r.stats.replaced.at(channels::kCartPoseOdom), OfflineRun::kStalePoses);
  EXPECT_EQ(r.stats.other.at("FOREIGN"), OfflineRun::kForeign);
  EXPECT_EQ(r.stats.other.at(channels::kGroundTruth), r.sim_counts.at(channels::kGroundTruth));
  EXPECT_EQ(r.stats.other.count(channels::kGyro), 0u);  // an estimator input
  EXPECT_EQ(r.stats.decode_errors, 0);
  const int64_t sensors = r.sim_counts.at(channels::kEncoders) + r.sim_counts.at(channels::kGyro) +
                          r.sim_counts.at(channels::kMocapPoints) + r.sim_counts.at(channels::kMocapLayout);
  EXPECT_EQ(r.stats.handled, sensors);
  const auto out = countLog(r.out);
  // One odometry and one gyro pose per encoder sample, foot poses and markers per mocap frame (docs/processes.md).
  EXPECT_EQ(out.at(channels::kCartPoseOdom), r.sim_counts.at(channels::kEncoders));
  EXPECT_EQ(out.at(channels::kCartPoseGyro), r.sim_counts.at(channels::kEncoders));
  EXPECT_EQ(out.at(channels::kCartPoseFoot), r.sim_counts.at(channels::kMocapPoints));
  EXPECT_EQ(out.at(channels::kMarkersWorldPoints), r.sim_counts.at(channels::kMocapPoints));
  // The fused method live, and at the end its smoothed poses and the markers placed with them (the default markers
  // method is fused; a frame needs a valid smoothed pose on either side of it: the first encoder instants have none).
  EXPECT_EQ(out.at(methodInfo(Method::kFused)->channel), r.sim_counts.at(channels::kEncoders));
  EXPECT_EQ(out.at(methodInfo(Method::kFusedSmoothed)->channel), r.sim_counts.at(channels::kEncoders));
  EXPECT_EQ(r.stats.smoothed_markers, out.at(channels::kMarkersWorldSmoothedPoints));
  EXPECT_LE(out.at(channels::kMarkersWorldSmoothedPoints), r.sim_counts.at(channels::kMocapPoints));
  EXPECT_GE(out.at(channels::kMarkersWorldSmoothedPoints), r.sim_counts.at(channels::kMocapPoints) - 2);
  EXPECT_EQ(out.at("FOREIGN"), OfflineRun::kForeign);
  int64_t outputs = 0;
  for (const auto& [ch, n] : out) outputs += channels::isEstimatorChannel(ch) ? n : 0;
  EXPECT_EQ(outputs, r.stats.published);
}

// Without --with-inputs the output is LOG_SOURCE (the input's path from the output's folder, its size) and then
// only what the estimator computed; read as a session (io::SessionReader) it is, channel by channel, event for event,
// the output that copies the input.
TEST(ToolsOffline, WritesWhatItComputedAfterItsSourceAndTheSessionReaderGivesBackTheCopy) {
  OfflineRun copied(false);
  OfflineRun r(false, false);
  const auto out = test::readLog(r.out);
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out.front().channel, channels::kLogSource);
  const auto src = decode<log_source_t>(out.front().data.data(), out.front().data.size());
  ASSERT_TRUE(src.has_value());
  EXPECT_EQ(src->path, "in.lcmlog");
  EXPECT_EQ(src->bytes, static_cast<int64_t>(std::filesystem::file_size(r.in)));
  EXPECT_TRUE(src->replaced);
  EXPECT_EQ(tools::loginfo::readFile(r.out).source, "in.lcmlog (mocart-offline)");  // what loginfo says it came from
  int64_t outputs = 0;
  for (size_t i = 1; i < out.size(); ++i) {
    EXPECT_TRUE(channels::isEstimatorChannel(out[i].channel)) << out[i].channel;
    ++outputs;
  }
  EXPECT_EQ(outputs, r.stats.published);
  EXPECT_EQ(r.stats.other.at("FOREIGN"), OfflineRun::kForeign);  // counted, left in the input
  // Per channel the same events in the same order at the same times as the copy; between channels, time order (at
  // one instant the copy puts an input's outputs right after it, the merge all the inputs of that instant first).
  std::map<std::string, std::vector<LogEvent>> want, got;
  for (auto& e : test::readLog(copied.out)) want[e.channel].push_back(std::move(e));
  io::SessionReader merged(r.out);
  EXPECT_EQ(merged.sourcePath(), r.in);
  LogEvent ev;
  ASSERT_TRUE(merged.next(ev));
  EXPECT_EQ(ev.channel, channels::kLogSource);
  int64_t last = INT64_MIN;
  while (merged.next(ev)) {
    EXPECT_GE(ev.timestamp_us, last);
    last = ev.timestamp_us;
    got[ev.channel].push_back(ev);
  }
  ASSERT_EQ(got.size(), want.size());
  for (const auto& [ch, w] : want) {
    const auto& g = got[ch];
    ASSERT_EQ(g.size(), w.size()) << ch;
    for (size_t k = 0; k < w.size(); ++k) {
      ASSERT_EQ(g[k].timestamp_us, w[k].timestamp_us) << ch << " " << k;
      ASSERT_EQ(g[k].data, w[k].data) << ch << " " << k;
    }
  }
  EXPECT_EQ(merged.stats().events, static_cast<int64_t>(out.size() + test::readLog(r.in).size()));
}

// An output whose input is gone, or is not the log it was computed from (another size), is refused with both named.
TEST(ToolsOffline, AnOutputWhoseInputIsMissingOrChangedIsAnInputError) {
  OfflineRun r(false, false);
  EXPECT_TRUE(io::logSource(r.in).path.empty());  // a log that names no input
  { std::ofstream(r.in, std::ios::app) << "x"; }
  try {
    io::SessionReader s(r.out);
    ADD_FAILURE() << "an input of another size was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not the log it was computed from"), std::string::npos) << e.what();
  }
  std::filesystem::remove(r.in);
  try {
    io::SessionReader s(r.out);
    ADD_FAILURE() << "a missing input was not noticed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("in.lcmlog"), std::string::npos) << e.what();
  }
}

// The input's path is kept relative to the output's folder, so the two can move together.
TEST(ToolsOffline, TheSourceIsFoundFromTheOutputsFolderWhenBothMove) {
  OfflineRun r(false, false, "sub/out.lcmlog");
  const auto out = test::readLog(r.out);
  const auto src = decode<log_source_t>(out.front().data.data(), out.front().data.size());
  ASSERT_TRUE(src.has_value());
  EXPECT_EQ(src->path, "../in.lcmlog");
  const std::string moved = r.dir.file("moved");
  std::filesystem::create_directories(moved + "/sub");
  std::filesystem::rename(r.in, moved + "/in.lcmlog");
  std::filesystem::rename(r.out, moved + "/sub/out.lcmlog");
  io::SessionReader s(moved + "/sub/out.lcmlog");
  EXPECT_EQ(s.sourcePath(), moved + "/in.lcmlog");
}

// At the end of the log the foot method's speed filter, smoothed over the whole session, is published on its own
// channel: one pose per mocap frame, in time order, ending where the live filter ended (the last smoothed step is
// the last filtered one).
TEST(ToolsOffline, PublishesTheSmoothedFootPosesAtTheEnd) {
  OfflineRun r(false);
  std::vector<cart_pose_t> smoothed;
  cart_pose_t last_foot{};
  for (const auto& ev : test::readLog(r.out)) {
    const bool is_smoothed = ev.channel == "CART_POSE_FOOT_SMOOTHED";
    if (!is_smoothed && ev.channel != channels::kCartPoseFoot) continue;
    const auto p = decode<cart_pose_t>(ev.data.data(), ev.data.size());
    ASSERT_TRUE(p.has_value());
    if (is_smoothed)
      smoothed.push_back(*p);
    else
      last_foot = *p;
  }
  ASSERT_EQ(static_cast<int64_t>(smoothed.size()), r.sim_counts.at(channels::kMocapPoints));
  for (size_t k = 1; k < smoothed.size(); ++k) ASSERT_GT(smoothed[k].utime, smoothed[k - 1].utime) << k;
  EXPECT_EQ(static_cast<int>(smoothed.front().method), static_cast<int>(cart_pose_t::METHOD_FOOT_SMOOTHED));
  EXPECT_EQ(smoothed.back().utime, last_foot.utime);
  EXPECT_DOUBLE_EQ(smoothed.back().distance_m, last_foot.distance_m);
  EXPECT_GT(smoothed.back().distance_m, 19.0);  // the 20 m walk
}

TEST(ToolsOffline, KeepsTheInputsEstimatorChannelsWhenAsked) {
  OfflineRun r(true);
  EXPECT_TRUE(r.stats.replaced.empty());
  EXPECT_EQ(countLog(r.out).at(channels::kCartPoseOdom),
            r.sim_counts.at(channels::kEncoders) + OfflineRun::kStalePoses);
}

TEST(ToolsSimlog, LikeRegeneratesARecordedSessionByteForByte) {
  test::TempDir dir;
  const SessionConfig session = loadSessionConfig("");
  sl::Request r;
  r.scenario = "shuttle";
  r.seed = 7;
  r.start_utime = 1'800'000'000'000'000;
  const sl::Written w = sl::write(r, session, dir.file("a.lcmlog"));
  const sl::Request back = sl::like(dir.file("a.lcmlog"));
  EXPECT_EQ(back.scenario, "shuttle");
  EXPECT_EQ(back.seed, 7u);
  EXPECT_EQ(back.start_utime, r.start_utime);
  sl::write(back, session, dir.file("b.lcmlog"));
  EXPECT_EQ(slurp(dir.file("a.lcmlog")), slurp(dir.file("b.lcmlog")));
  const sl::Written d = sl::describe(r, session);
  EXPECT_EQ(d.duration_s, w.duration_s);
  EXPECT_EQ(d.path_length_m, w.path_length_m);
  EXPECT_NEAR(w.path_length_m, 10.0, 1e-9);  // shuttle: a 10 m straight path, driven to its end and 5 m back
  EXPECT_EQ(static_cast<int64_t>(w.events), static_cast<int64_t>(test::readLog(dir.file("a.lcmlog")).size()));
}

TEST(ToolsSimlog, ALogWithoutSessionInfoIsAnInputError) {
  test::TempDir dir;
  LogWriter w(dir.file("x.lcmlog"));
  w.write(1, "FOREIGN", std::vector<uint8_t>(3));
  w.close();
  EXPECT_THROW(sl::like(dir.file("x.lcmlog")), InputError);
  EXPECT_THROW(sl::write(sl::Request{"figure_eight", 1, 0, ""}, loadSessionConfig(""), dir.file("y.lcmlog")),
               ConfigError);
}

TEST(ToolsEval, EvaluatesAnOfflineRunAndWritesTheReport) {
  OfflineRun r(false);
  tools::eval::Request req;
  req.logs = {r.out, r.in};
  req.report_dir = r.dir.file("report");
  const auto in = tools::eval::run(req);
  ASSERT_EQ(in.protocol.size(), 2u);
  EXPECT_EQ(in.protocol[0].kind, "straight");
  EXPECT_TRUE(in.protocol[0].has_truth);
  EXPECT_NEAR(in.protocol[0].true_length_m, 20.0, 0.5);  // straight_20m, measured along the simulated truth
  bool odometry = false;
  for (const auto& m : in.protocol[0].methods) {
    if (m.method != Method::kOdom) continue;
    odometry = true;
    EXPECT_TRUE(m.valid);
    EXPECT_LT(std::abs(m.forward_err_pct), 10.0);  // the paper's odometry: a few % (Table 1)
  }
  EXPECT_TRUE(odometry);
  // Every registered method is scored, the fused one and its smoothed variant included, and listed in the summary.
  int fused = 0;
  for (const auto& m : in.protocol[0].methods) {
    if (m.method != Method::kFused && m.method != Method::kFusedSmoothed) continue;
    ++fused;
    EXPECT_TRUE(m.valid);
    EXPECT_LT(std::abs(m.forward_err_pct), 1.0);  // wheel distance: the simulated diameters are 0.1 % off
  }
  EXPECT_EQ(fused, 2);
  EXPECT_NE(tools::eval::summary(in).find("fused_smoothed"), std::string::npos);
  // The input log has no poses (its stale ones are 9 zero bytes): said in the notes, and the foreign channel too.
  auto noted = [&](const std::string& what) {
    for (const auto& n : in.notes) {
      if (n.find(what) != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(noted("6 messages on unknown channel FOREIGN skipped"));
  EXPECT_TRUE(std::filesystem::exists(req.report_dir + "/report.md"));
  EXPECT_TRUE(std::filesystem::exists(req.report_dir + "/summary.json"));
  EXPECT_FALSE(in.plots.empty());
  EXPECT_NE(tools::eval::summary(in).find("paper"), std::string::npos);
}

TEST(ToolsOffline, SmoothedMarkersNeedAMarkersMethodWithASmoothedVariant) {
  EXPECT_EQ(off::smoothedVariant(Method::kFused), methodInfo(Method::kFusedSmoothed));
  EXPECT_EQ(off::smoothedVariant(Method::kGyro), nullptr);
  test::TempDir dir;
  const std::string in = dir.file("in.lcmlog");
  test::writeLog(in, test::simulated("straight_20m", 3));
  EstimatorConfig cfg = loadSessionConfig("").estimator;
  cfg.markers_method = Method::kGyro;
  LogWriter w(dir.file("out.lcmlog"));
  std::string note;
  EXPECT_EQ(off::writeSmoothedMarkers(in, {}, cfg, w, 0, note), 0);
  EXPECT_NE(note.find("gyro has no smoothed variant"), std::string::npos) << note;
  // A smoothed variant but no poses of it (e.g. a session without encoders): none written, and said why.
  cfg.markers_method = Method::kFused;
  note.clear();
  EXPECT_EQ(off::writeSmoothedMarkers(in, {}, cfg, w, 0, note), 0);
  EXPECT_NE(note.find("no fused_smoothed poses"), std::string::npos) << note;
  w.close();
}

TEST(ToolsOffline, ProgressCountsTheInputReadOnceOrTwice) {
  test::TempDir dir;
  const std::string in = dir.file("in.lcmlog");
  {
    LogWriter w(in);
    for (const auto& e : test::simulated("straight_20m", 3)) w.write(e.utime, e.channel, e.bytes);
  }
  for (const bool smooth : {false, true}) {
    LogReader reader(in);
    const int64_t size = reader.fileSize();
    LogWriter writer(dir.file(smooth ? "s.lcmlog" : "n.lcmlog"));
    off::Options opt;
    opt.smooth = smooth;
    std::vector<std::pair<int64_t, int64_t>> calls;
    opt.on_progress = [&](int64_t done, int64_t total) { calls.emplace_back(done, total); };
    off::run(reader, writer, loadSessionConfig("").estimator, opt);
    ASSERT_FALSE(calls.empty());
    const int64_t want_total = smooth ? 2 * size : size;  // the smoother's second pass reads the input again
    bool rising = true;
    for (size_t i = 0; i < calls.size(); ++i) {
      EXPECT_EQ(calls[i].second, want_total);
      if (i && calls[i].first < calls[i - 1].first) rising = false;
    }
    EXPECT_TRUE(rising);
    EXPECT_EQ(calls.back().first, want_total);  // ends at 100 %
  }
}

TEST(ToolsSimlog, ProgressRisesToTheScenariosDurationAndLeavesTheBytesAlone) {
  test::TempDir dir;
  const SessionConfig session = loadSessionConfig("");
  sl::Request r;
  r.scenario = "straight_20m";
  r.seed = 3;
  std::vector<std::pair<double, double>> calls;
  const sl::Written w =
      sl::write(r, session, dir.file("p.lcmlog"), [&](double done, double total) { calls.emplace_back(done, total); });
  sl::write(r, session, dir.file("q.lcmlog"));
  EXPECT_EQ(slurp(dir.file("p.lcmlog")), slurp(dir.file("q.lcmlog")));  // progress changes nothing written
  ASSERT_GT(calls.size(), 10u);
  bool rising = true;
  for (size_t i = 0; i < calls.size(); ++i) {
    EXPECT_DOUBLE_EQ(calls[i].second, w.duration_s);
    if (i && calls[i].first < calls[i - 1].first - 1e-9) rising = false;
  }
  EXPECT_TRUE(rising);
  EXPECT_NEAR(calls.back().first, w.duration_s, 1e-9);
}

// The output written in the background is the same file as written by the caller, and a full disk (/dev/full) stops
// the run with the writer's error: at the latest when the writer is closed (the last buffer), never silently.
TEST(ToolsOffline, TheOutputWrittenInTheBackgroundIsTheSameAndAFullDiskStopsTheRun) {
  test::TempDir dir;
  const std::string in = dir.file("in.lcmlog");
  {
    LogWriter w(in);
    for (const auto& e : test::simulated("straight_20m", 3)) w.write(e.utime, e.channel, e.bytes);
  }
  LogWriter::Options bg;
  bg.background = true;
  const auto cfg = loadSessionConfig("").estimator;
  {
    LogReader r1(in), r2(in);
    LogWriter w1(dir.file("fg.lcmlog")), w2(dir.file("bg.lcmlog"), bg);
    off::run(r1, w1, cfg, off::Options{});
    off::run(r2, w2, cfg, off::Options{});
  }
  EXPECT_GT(slurp(dir.file("bg.lcmlog")).size(), 400'000u);
  EXPECT_EQ(slurp(dir.file("bg.lcmlog")), slurp(dir.file("fg.lcmlog")));
  for (const int threads : {1, 2}) {  // on two, the error can come while a second pass reads ahead on its own thread
    for (const size_t buffer : {size_t{1} << 20, size_t{64} << 20}) {  // fails mid-run; fails only at close()
      LogReader r(in);
      bg.buffer_bytes = buffer;
      LogWriter w("/dev/full", bg);
      off::Options opt;
      opt.threads = threads;
      try {
        off::run(r, w, cfg, opt);
        ADD_FAILURE() << "no error for /dev/full with a " << buffer << "-byte buffer, " << threads << " threads";
      } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
      }
    }
  }
}

TEST(ToolsOffline, TheSameBytesOnOneThreadOrSeveral) {
  // The input read and decoded ahead of the estimator, the smoothers side by side and the second passes read on a
  // thread of their own (Options::threads): the output must not change by a byte, with or without the input copied.
  // Once with the default config, once with a stationary reference in view, so that the shake pass (the third) runs
  // too.
  test::TempDir dir;
  const std::string in = dir.file("in.lcmlog");
  std::string label;
  {
    LogWriter w(in);
    for (const auto& e : test::simulated("straight_20m", 3)) {
      marker_layout_t m;
      if (label.empty() && e.channel == channels::kMocapLayout &&
          compact::soundLayout(e.bytes.data(), e.bytes.size(), &m))
        label = m.labels.at(0);
      w.write(e.utime, e.channel, e.bytes);
    }
  }
  ASSERT_FALSE(label.empty());
  auto with_ref = loadSessionConfig("").estimator;
  with_ref.vibration.stationary_labels = {label};
  int k = 0;
  for (const bool with_inputs : {false, true}) {
    for (const auto& cfg : {loadSessionConfig("").estimator, with_ref}) {
      std::string one;
      for (const int threads : {1, 2, 3}) {
        const std::string out = dir.file("out" + std::to_string(k++) + ".lcmlog");
        LogReader r(in);
        LogWriter w(out);
        off::Options opt;
        opt.threads = threads;
        opt.with_inputs = with_inputs;
        const off::Stats s = off::run(r, w, cfg, opt);
        EXPECT_GT(s.smoothed_markers, 1000);
        if (!cfg.vibration.stationary_labels.empty()) {
          EXPECT_GT(s.smoothed_vibration, 1000) << threads;
        }
        if (threads == 1) {
          one = slurp(out);
          EXPECT_GT(one.size(), 400'000u);
        } else {
          EXPECT_TRUE(slurp(out) == one) << threads << " threads: not the bytes of one; with_inputs " << with_inputs;
        }
      }
    }
  }
}

TEST(ToolsParallel, EveryPieceRunsOnceAndTheFirstErrorIsThrownAfterAllStop) {
  for (const int threads : {0, 1, 2, 5}) {
    std::vector<int> ran(37, 0);
    tools::forEachIndex(ran.size(), threads, [&](size_t i) { ++ran[i]; });
    EXPECT_EQ(ran, std::vector<int>(37, 1)) << threads;
  }
  for (const int threads : {1, 2}) {
    std::atomic<int> started{0};
    try {
      tools::forEachIndex(100, threads, [&](size_t i) {
        ++started;
        if (i == 3) throw std::runtime_error("piece 3");
      });
      ADD_FAILURE() << "no error with " << threads;
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "piece 3");
    }
    if (threads == 1) {
      EXPECT_EQ(started.load(), 4) << "one thread: nothing after the piece that threw";
    }
  }
}

TEST(ToolsParallel, MakeAheadTakesEveryItemInOrderAndStopsTheMakerOnAnError) {
  std::vector<int> got;
  tools::makeAhead<int>(
      [](auto&& slot, auto&& between) {
        for (int i = 0; i < 2000; ++i) slot() = i, between();
      },
      [&](int& x) { got.push_back(x); });
  ASSERT_EQ(got.size(), 2000u);
  for (int i = 0; i < 2000; ++i) ASSERT_EQ(got[static_cast<size_t>(i)], i);
  // The maker's error comes after the items it made before it.
  got.clear();
  try {
    tools::makeAhead<int>(
        [](auto&& slot, auto&& between) {
          for (int i = 0; i < 300; ++i) slot() = i, between();
          throw std::runtime_error("maker");
        },
        [&](int& x) { got.push_back(x); });
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "maker");
  }
  EXPECT_EQ(got.size(), 300u);
  // The taker's error stops the maker (at its next between()) long before its million items.
  std::atomic<int> made{0};
  try {
    tools::makeAhead<int>(
        [&](auto&& slot, auto&& between) {
          for (int i = 0; i < 1'000'000; ++i) slot() = i, ++made, between();
        },
        [](int& x) {
          if (x == 10) throw std::runtime_error("taker");
        });
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "taker");
  }
  EXPECT_LT(made.load(), 100'000);
}
