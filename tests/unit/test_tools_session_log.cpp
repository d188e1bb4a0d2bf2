// The session-log reader (tools/lib session_log.hpp) on a simulated session run through mocart-offline's library:
// every channel counted, every message of the channels it reads decoded and kept in order, a foreign channel and
// undecodable messages counted (never silently dropped), the heavy parts left out on request.
#include "test_tools_util.hpp"

#include "mocart/analysis/evaluation.hpp"
#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/io/session_log.hpp"
#include "mocart/process.hpp"
#include "mocart/tools/calibrate.hpp"
#include "mocart/tools/eval_session.hpp"
#include "mocart/tools/offline.hpp"

#include <gtest/gtest.h>
#include "mocart/compact_markers.hpp"

#include <cmath>
#include <filesystem>

using namespace mocart;
namespace slog = mocart::tools::session_log;

namespace {
constexpr int64_t kForeign = 5;     // FOREIGN events written into the input
constexpr int64_t kBadPoses = 3;    // CART_POSE_GYRO events of 9 junk bytes
constexpr int64_t kBadMarkers = 2;  // MARKERS_WORLD events of 7 junk bytes

/// straight_20m through mocart-offline (smoothed, with its inputs), then junk appended: a foreign channel, bad poses,
/// bad markers.
struct Session {
  test::TempDir dir;
  std::string sim = dir.file("sim.lcmlog"), off = dir.file("off.lcmlog"), log = dir.file("log.lcmlog");
  Session() {
    test::writeLog(sim, test::simulated("straight_20m", 3));
    {
      LogReader reader(sim);
      LogWriter writer(off);
      tools::offline::Options opt;
      opt.with_inputs = true;  // one log of the whole session, into which the junk goes
      tools::offline::run(reader, writer, loadSessionConfig("").estimator, opt);
    }
    const auto events = test::readLog(off);
    LogWriter w(log);
    for (const auto& e : events) w.write(e.timestamp_us, e.channel, e.data);
    const int64_t t = events.back().timestamp_us;
    for (int i = 0; i < kForeign; ++i) w.write(t, "FOREIGN", std::vector<uint8_t>(3, 7));
    for (int i = 0; i < kBadPoses; ++i) w.write(t, channels::kCartPoseGyro, std::vector<uint8_t>(9, 1));
    for (int i = 0; i < kBadMarkers; ++i) w.write(t, channels::kMarkersWorld, std::vector<uint8_t>(7, 2));
    w.close();
  }
};

const Session& session() {
  static const Session s;
  return s;
}

std::map<std::string, int64_t> countLog(const std::string& p) {
  std::map<std::string, int64_t> n;
  for (const auto& e : test::readLog(p)) ++n[e.channel];
  return n;
}
}  // namespace

TEST(ToolsSessionLog, EveryChannelIsCountedAndEveryReadChannelKeptInOrder) {
  const Session& s = session();
  const slog::SessionLog d = slog::read(s.log);
  const auto counts = countLog(s.log);
  EXPECT_EQ(d.channel_counts, counts);
  int64_t events = 0;
  for (const auto& [c, n] : counts) events += n;
  EXPECT_EQ(d.events, events);
  ASSERT_TRUE(d.info.has_value());
  EXPECT_EQ(d.info->scenario, "straight_20m");
  EXPECT_EQ(d.info->seed, 3);
  EXPECT_EQ(d.info->path_kind, "straight");
  // Every good message of the channels read is kept: the channel's count less what did not decode.
  EXPECT_EQ(static_cast<int64_t>(d.truth.size()), counts.at(channels::kGroundTruth));
  // (The bad markers went on the legacy MARKERS_WORLD: read as such, and refused.)
  EXPECT_EQ(static_cast<int64_t>(d.mocap.size()), counts.at(channels::kMocapPoints));
  EXPECT_EQ(static_cast<int64_t>(d.markers_world.size()), counts.at(channels::kMarkersWorldPoints));
  EXPECT_EQ(static_cast<int64_t>(d.markers_world_smoothed.size()), counts.at(channels::kMarkersWorldSmoothedPoints));
  for (const auto& [m, poses] : d.poses) {
    const std::string ch = poseChannel(m);
    const int64_t bad = ch == channels::kCartPoseGyro ? kBadPoses : 0;
    EXPECT_EQ(static_cast<int64_t>(poses.size()), counts.at(ch) - bad) << ch;
  }
  EXPECT_TRUE(d.poses.count(Method::kFusedSmoothed));
  EXPECT_TRUE(d.poses.count(Method::kFootSmoothed));
  EXPECT_TRUE(d.encoders.empty());  // inputs are not read by default
  EXPECT_TRUE(d.gyro.empty());
  // Ground truth keeps its exact markers and stance.
  ASSERT_FALSE(d.truth.empty());
  EXPECT_EQ(d.truth.front().markers.size(), sim::Scenario::markerLabels().size());
  bool stance_seen = false;
  for (const auto& t : d.truth) stance_seen = stance_seen || t.stance != 0;
  EXPECT_TRUE(stance_seen);
  EXPECT_TRUE(d.damage.empty());
}

TEST(ToolsSessionLog, MarkersAreTheMessagesValuesWithTheirLabels) {
  const Session& s = session();
  const slog::SessionLog d = slog::read(s.log);
  // The first MARKERS_WORLD_POINTS message and the layout before it, decoded independently.
  std::optional<markers_world_points_t> first;
  std::optional<marker_layout_t> layout;
  for (const auto& e : test::readLog(s.log)) {
    if (e.channel == channels::kMarkersWorldLayout && !layout) {
      layout = decode<marker_layout_t>(e.data.data(), e.data.size());
    }
    if (e.channel == channels::kMarkersWorldPoints) {
      first = decode<markers_world_points_t>(e.data.data(), e.data.size());
      break;
    }
  }
  ASSERT_TRUE(first.has_value());
  ASSERT_TRUE(layout.has_value());
  EXPECT_EQ(layout->layout_id, first->layout_id);
  ASSERT_FALSE(d.markers_world.empty());
  const WorldMarkers& w = d.markers_world.front();
  EXPECT_EQ(w.time_us, first->utime);
  EXPECT_EQ(w.frame_number, first->frame_number);
  EXPECT_EQ(static_cast<int>(w.method), first->method);
  EXPECT_EQ(w.cart.x_m, first->cart_x_m);
  ASSERT_EQ(w.markers.size(), static_cast<size_t>(first->num_markers));
  for (size_t i = 0; i < w.markers.size(); ++i) {
    EXPECT_EQ(w.markers[i].label, layout->labels[i]);
    EXPECT_EQ(w.markers[i].id, layout->ids[i]);
    EXPECT_EQ(w.markers[i].visible, first->x_um[i] != markers_world_points_t::NOT_SEEN);
    if (w.markers[i].visible) {
      EXPECT_EQ(w.markers[i].p_m.z(), first->z_um[i] * compact::kPositionUnitM);
    }
  }
  // The labels of the session, in stream order: the simulation's.
  EXPECT_EQ(slog::markerLabels(d.markers_world), sim::Scenario::markerLabels());
  EXPECT_EQ(slog::markerLabels(d.markers_world_smoothed), sim::Scenario::markerLabels());
}

TEST(ToolsSessionLog, ForeignAndUndecodableMessagesAreCountedWithTheReason) {
  const slog::SessionLog d = slog::read(session().log);
  EXPECT_EQ(d.unknown_channels.at("FOREIGN"), kForeign);
  EXPECT_EQ(d.unknownTotal(), kForeign);
  EXPECT_EQ(d.undecodable.at(channels::kCartPoseGyro), kBadPoses);
  EXPECT_EQ(d.undecodable.at(channels::kMarkersWorld), kBadMarkers);
  EXPECT_EQ(d.undecodableTotal(), kBadPoses + kBadMarkers);
  EXPECT_FALSE(d.first_undecodable_why.at(channels::kCartPoseGyro).empty());
  const std::string text = slog::skippedReport(d);
  EXPECT_NE(text.find("channel FOREIGN: 5 events (not a mocart channel: skipped)"), std::string::npos) << text;
  EXPECT_NE(text.find("channel CART_POSE_GYRO: 3 messages that do not decode, skipped (first: "), std::string::npos)
      << text;
}

TEST(ToolsSessionLog, TheHeavyPartsAreLeftOutOnRequestAndInputsReadOnRequest) {
  const Session& s = session();
  slog::ReadOptions opt;
  opt.markers = false;
  opt.mocap = false;
  opt.truth_markers = false;
  opt.inputs = true;
  const slog::SessionLog d = slog::read(s.log, opt);
  const auto counts = countLog(s.log);
  EXPECT_TRUE(d.markers_world.empty());
  EXPECT_TRUE(d.markers_world_smoothed.empty());
  EXPECT_TRUE(d.mocap.empty());
  ASSERT_EQ(static_cast<int64_t>(d.truth.size()), counts.at(channels::kGroundTruth));
  EXPECT_TRUE(d.truth.front().markers.empty());
  EXPECT_EQ(static_cast<int64_t>(d.encoders.size()), counts.at(channels::kEncoders));
  EXPECT_EQ(static_cast<int64_t>(d.gyro.size()), counts.at(channels::kGyro));
  // Markers not read are not decoded, so their junk is not counted as undecodable; the poses' junk still is.
  EXPECT_EQ(d.undecodable.count(channels::kMarkersWorld), 0u);
  EXPECT_EQ(d.undecodable.at(channels::kCartPoseGyro), kBadPoses);
  EXPECT_EQ(d.channel_counts, counts);
}

TEST(ToolsSessionLog, AMissingLogIsAnInputError) { EXPECT_THROW(slog::read("/nonexistent/mocart.lcmlog"), InputError); }

TEST(ToolsSessionLog, EvalAndCalibrateReadThroughItAndSayWhatWasSkipped) {
  const Session& s = session();
  const auto counts = countLog(s.log);
  const eval::SessionData e = eval::readSession(s.log);
  EXPECT_EQ(e.channel_counts, counts);
  EXPECT_EQ(e.unknown_channels.at("FOREIGN"), kForeign);
  EXPECT_EQ(e.undecodable, kBadPoses);  // eval reads no markers: their junk is not decoded
  EXPECT_EQ(static_cast<int64_t>(e.truth.size()), counts.at(channels::kGroundTruth));
  EXPECT_EQ(static_cast<int64_t>(e.poses.at(Method::kGyro).size()), counts.at(channels::kCartPoseGyro) - kBadPoses);
  EXPECT_EQ(e.scenario, "straight_20m");
  const tools::calibrate::Session c = tools::calibrate::readSession(s.log);
  EXPECT_EQ(static_cast<int64_t>(c.encoders.size()), counts.at(channels::kEncoders));
  EXPECT_EQ(static_cast<int64_t>(c.gyro.size()), counts.at(channels::kGyro));
  EXPECT_EQ(c.path_kind, "straight");
  tools::calibrate::Request req;
  req.straights = {s.log};
  const tools::calibrate::Result r = tools::calibrate::run(req);
  bool said = false;
  for (const auto& l : r.lines)
    said = said || l == "skipped in log.lcmlog: channel FOREIGN: 5 events (not a mocart channel: skipped)";
  EXPECT_TRUE(said);
}

TEST(ToolsSessionLog, ADamagedLogIsReadUpToTheDamageAndTheReportSaysWhere) {
  const Session& s = session();
  const std::string cut = s.dir.file("cut.lcmlog");
  const auto size = std::filesystem::file_size(s.log);
  std::filesystem::copy_file(s.log, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, size / 2 + 3);  // mid-event
  const slog::SessionLog d = slog::read(cut);
  EXPECT_TRUE(d.read_stats.truncated);
  EXPECT_GT(d.events, 0);
  EXPECT_LT(d.events, slog::read(s.log).events);
  EXPECT_NE(slog::skippedReport(d).find("truncated: the event at byte "), std::string::npos) << slog::skippedReport(d);
}
