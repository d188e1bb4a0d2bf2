// mocart-export's library: the marker grid (lost frames, occluded markers, frames out of order, the mocap rate),
// the C3D read back with ezc3d (labels, mm, missing points, the EVENT group), the TRC's layout and axes, TUM and CSV
// rows, the option parsers, and a whole run on a simulated session through mocart-offline.
#include "test_tools_util.hpp"

#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/io/export.hpp"
#include "mocart/io/marker_files.hpp"
#include "mocart/process.hpp"
#include "mocart/tools/offline.hpp"

#include <ezc3d/ezc3d_all.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

using namespace mocart;
namespace ex = mocart::tools::exporter;

namespace {
constexpr double kRateHz = 100.0;
constexpr int64_t kStepUs = 10000;  // 100 Hz
constexpr int64_t kT0 = 1700000000000000;
constexpr double kFloatMm = 0.01;  // C3D stores float32 mm: a few um at 10 m

Marker marker(const std::string& label, double x, double y, double z, bool visible = true) {
  Marker m;
  m.label = label;
  m.p_m = visible ? Eigen::Vector3d(x, y, z) : Eigen::Vector3d::Constant(kNaN);
  m.visible = visible;
  m.residual_m = visible ? 0.0005 : kNaN;
  return m;
}

WorldMarkers frame(int64_t number, std::vector<Marker> markers) {
  WorldMarkers w;
  w.frame_number = number;
  w.time_us = kT0 + (number - 10) * kStepUs;
  w.method = Method::kFusedSmoothed;
  w.markers = std::move(markers);
  return w;
}

/// Frames 10, 11, 13 (12 lost), 11 again (out of order); B invisible in 11, C only in 13.
std::vector<WorldMarkers> synthetic() {
  return {frame(10, {marker("A", 1.0, 2.0, 0.1), marker("B", 1.5, -2.0, 0.2)}),
          frame(11, {marker("A", 1.1, 2.0, 0.1), marker("B", 0, 0, 0, false)}),
          frame(13, {marker("A", 1.3, 2.0, 0.1), marker("B", 1.8, -2.0, 0.2), marker("C", 12.345678, -3.25, 1.0)}),
          frame(11, {marker("A", 9.0, 9.0, 9.0)})};
}

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::vector<std::string>> rows(const std::string& text, char sep) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::string cur;
    for (char c : line) {
      if (c == sep) {
        f.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    f.push_back(cur);
    out.push_back(f);
  }
  return out;
}
}  // namespace

TEST(ToolsExport, TheGridHasARowPerFrameNumberAndCountsWhatIsMissing) {
  const ex::MarkerTable t = ex::buildTable(synthetic(), channels::kMarkersWorldSmoothed);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"A", "B", "C"}));
  ASSERT_EQ(t.p.size(), 4u);  // frames 10..13
  EXPECT_DOUBLE_EQ(t.rate_hz, kRateHz);
  EXPECT_EQ(t.first_frame_number, 10);
  EXPECT_EQ(t.lost_frames, 1);
  EXPECT_EQ(t.out_of_order, 1);
  // Missing: row 0 C, row 1 B and C, row 2 (lost) all three; row 3 none.
  EXPECT_EQ(t.missing_samples, 6);
  EXPECT_EQ(t.occluded_samples, 3);
  EXPECT_FALSE(t.present[2]);
  EXPECT_EQ(t.utime[2], kT0 + 2 * kStepUs);  // a lost frame's time from the rate
  EXPECT_DOUBLE_EQ(t.p[3][2].x(), 12.345678);
  EXPECT_FALSE(t.p[1][1].allFinite());
  EXPECT_DOUBLE_EQ(t.p[1][0].x(), 1.1);  // the out-of-order frame 11 did not overwrite the first
  EXPECT_EQ(ex::rowMarkers(t, 1).size(), 1u);
  EXPECT_TRUE(ex::rowMarkers(t, 2).empty());
}

TEST(ToolsExport, TheRateIsMeasuredAndSnappedToAWholeHzOnlyWhenClose) {
  constexpr int64_t kStep120 = 8333;  // 120 Hz in whole us: measures 120.005 Hz
  std::vector<WorldMarkers> f;
  for (int k = 0; k < 1200; ++k) {
    f.push_back(frame(k, {marker("A", 0, 0, 0)}));
    f.back().time_us = kT0 + k * kStep120;
  }
  const ex::MarkerTable t = ex::buildTable(f, channels::kMarkersWorld);
  EXPECT_NEAR(t.measured_rate_hz, 1e6 / kStep120, 1e-6);
  EXPECT_DOUBLE_EQ(t.rate_hz, 120.0);
  constexpr int64_t kOddStep = 9000;  // 111.11 Hz: not near a whole number, kept as measured
  for (size_t k = 0; k < f.size(); ++k) f[k].time_us = kT0 + static_cast<int64_t>(k) * kOddStep;
  EXPECT_NEAR(ex::buildTable(f, channels::kMarkersWorld).rate_hz, 1e6 / kOddStep, 1e-9);
  EXPECT_THROW(ex::buildTable({f[0]}, channels::kMarkersWorld), InputError);
  f.back().frame_number = int64_t{1} << 40;  // a jump in the numbering: not a grid of 2^40 rows
  EXPECT_THROW(ex::buildTable(f, channels::kMarkersWorld), InputError);
}

TEST(ToolsExport, C3dReadsBackWithEzc3dInMmWithMissingPointsAndEvents) {
  test::TempDir dir;
  const ex::MarkerTable t = ex::buildTable(synthetic(), channels::kMarkersWorldSmoothed);
  const std::vector<ex::Event> events{{0.01, "Foot Strike", "Left"}, {61.25, "Foot Off", "Right"}};
  ex::writeC3d(dir.file("m.c3d"), t, events);
  ezc3d::c3d c(dir.file("m.c3d"));
  EXPECT_EQ(c.parameters().group("POINT").parameter("LABELS").valuesAsString(),
            (std::vector<std::string>{"A", "B", "C"}));
  EXPECT_NEAR(c.header().frameRate(), kRateHz, 1e-4);
  ASSERT_EQ(c.data().nbFrames(), 4u);
  EXPECT_EQ(c.parameters().group("POINT").parameter("UNITS").valuesAsString().at(0), "mm");
  const auto& p = c.data().frame(3).points().point(2);
  EXPECT_NEAR(p.x(), 12345.678, kFloatMm);
  EXPECT_NEAR(p.y(), -3250.0, kFloatMm);
  EXPECT_NEAR(p.z(), 1000.0, kFloatMm);
  EXPECT_GE(p.residual(), 0.0);
  EXPECT_LT(c.data().frame(1).points().point(1).residual(), 0.0);                              // occluded
  for (int m = 0; m < 3; ++m) EXPECT_LT(c.data().frame(2).points().point(m).residual(), 0.0);  // lost frame
  const auto& ev = c.parameters().group("EVENT");
  EXPECT_EQ(ev.parameter("USED").valuesAsInt().at(0), 2);
  EXPECT_EQ(ev.parameter("LABELS").valuesAsString(), (std::vector<std::string>{"Foot Strike", "Foot Off"}));
  EXPECT_EQ(ev.parameter("CONTEXTS").valuesAsString(), (std::vector<std::string>{"Left", "Right"}));
  const auto times = ev.parameter("TIMES").valuesAsDouble();
  ASSERT_EQ(times.size(), 4u);
  constexpr double kFloatS = 1e-5;
  EXPECT_NEAR(times[0], 0.0, kFloatS);
  EXPECT_NEAR(times[1], 0.01, kFloatS);
  EXPECT_NEAR(times[2], 1.0, kFloatS);  // 61.25 s = 1 min 1.25 s
  EXPECT_NEAR(times[3], 1.25, kFloatS);
  EXPECT_EQ(c.parameters().group("MOCART").parameter("SOURCE").valuesAsString().at(0), "MARKERS_WORLD_SMOOTHED");
}

TEST(ToolsExport, MoreEventsThanAC3dParameterHoldsContinueInEvent2AndAllReadBack) {
  // A long walk has more than 255 events; a C3D parameter dimension is one byte. 600 events: EVENT 255, EVENT2 255,
  // EVENT3 90, and mocart's own reader (readC3d) gives back all 600 in order.
  test::TempDir dir;
  const ex::MarkerTable t = ex::buildTable(synthetic(), channels::kMarkersWorldSmoothed);
  std::vector<ex::Event> events;
  for (int i = 0; i < 600; ++i)
    events.push_back({0.01 * i, i % 2 ? "Foot Off" : "Foot Strike", i % 4 < 2 ? "Left" : "Right"});
  ex::writeC3d(dir.file("m.c3d"), t, events);
  ezc3d::c3d c(dir.file("m.c3d"));
  EXPECT_EQ(c.parameters().group("EVENT").parameter("USED").valuesAsInt().at(0), 255);
  EXPECT_EQ(c.parameters().group("EVENT2").parameter("USED").valuesAsInt().at(0), 255);
  EXPECT_EQ(c.parameters().group("EVENT3").parameter("USED").valuesAsInt().at(0), 90);
  const drivers::MarkerFile f = drivers::readC3d(dir.file("m.c3d"), "auto");
  ASSERT_EQ(f.events.size(), 600u);
  for (size_t i : {0u, 254u, 255u, 599u}) {
    EXPECT_NEAR(f.events[i].time_s, 0.01 * static_cast<double>(i), 1e-5) << i;
    EXPECT_EQ(f.events[i].label, events[i].label) << i;
    EXPECT_EQ(f.events[i].context, events[i].context) << i;
  }
}

TEST(ToolsExport, TrcIsOpenSimsLayoutWithEmptyFieldsForMissingAndYUpOnRequest) {
  test::TempDir dir;
  const ex::MarkerTable t = ex::buildTable(synthetic(), channels::kMarkersWorld);
  ex::writeTrc(dir.file("z.trc"), t, ex::Up::kZ);
  ex::writeTrc(dir.file("y.trc"), t, ex::Up::kY);
  const auto z = rows(slurp(dir.file("z.trc")), '\t');
  const auto y = rows(slurp(dir.file("y.trc")), '\t');
  ASSERT_EQ(z.size(), 6u + 4u);  // 5 header lines, a blank line, 4 rows
  EXPECT_EQ(z[0][0], "PathFileType");
  EXPECT_EQ(z[0][1], "4");
  EXPECT_EQ(z[2][2], "4");   // NumFrames
  EXPECT_EQ(z[2][3], "3");   // NumMarkers
  EXPECT_EQ(z[2][4], "mm");  // Units
  EXPECT_EQ(z[3][2], "A");
  EXPECT_EQ(z[3][5], "B");
  EXPECT_EQ(z[3][8], "C");
  EXPECT_EQ(z[4][2], "X1");
  EXPECT_TRUE(z[5].size() == 1 && z[5][0].empty());
  const auto& last = z[9];  // frame 13: C at (12.345678, -3.25, 1.0) m
  ASSERT_EQ(last.size(), 2u + 9u);
  EXPECT_EQ(last[0], "4");
  EXPECT_NEAR(std::stod(last[1]), 3 / kRateHz, 1e-9);
  EXPECT_NEAR(std::stod(last[8]), 12345.678, 1e-5);
  EXPECT_NEAR(std::stod(last[9]), -3250.0, 1e-5);
  // Y up: (X, Y, Z) = (x, z, -y).
  EXPECT_NEAR(std::stod(y[9][8]), 12345.678, 1e-5);
  EXPECT_NEAR(std::stod(y[9][9]), 1000.0, 1e-5);
  EXPECT_NEAR(std::stod(y[9][10]), 3250.0, 1e-5);
  // Row 2 (frame 12, lost): every field empty; 2 + 9 fields and the one more tab OpenSim's reader needs when a row
  // ends in an empty field (it drops the last one).
  ASSERT_EQ(z[8].size(), 12u);
  for (size_t i = 2; i < 12; ++i) EXPECT_TRUE(z[8][i].empty()) << i;
  EXPECT_EQ(z[9].size(), 11u);   // a row ending in a value: no extra tab
  EXPECT_TRUE(z[7][5].empty());  // B occluded in frame 11
}

TEST(ToolsExport, TumHasValidPosesOnlyAndYawAsAQuaternionAboutZ) {
  test::TempDir dir;
  std::vector<CartPose> poses(3);
  for (int i = 0; i < 3; ++i) {
    poses[i].time_us = kT0 + i * 123457;
    poses[i].x_m = i;
    poses[i].yaw_rad = M_PI / 2;
    poses[i].valid = i > 0;
    poses[i].covariance[0] = 4e-4;
  }
  EXPECT_EQ(ex::writeTum(dir.file("p.tum"), poses), 2);
  const auto r = rows(slurp(dir.file("p.tum")), ' ');
  ASSERT_EQ(r.size(), 2u);
  ASSERT_EQ(r[0].size(), 8u);
  EXPECT_EQ(r[0][0], "1700000000.123457");
  EXPECT_NEAR(std::stod(r[0][6]), std::sqrt(0.5), 1e-9);  // qz
  EXPECT_NEAR(std::stod(r[0][7]), std::sqrt(0.5), 1e-9);  // qw
  EXPECT_EQ(ex::writePosesCsv(dir.file("p.csv"), poses, kT0), 3);
  const auto c = rows(slurp(dir.file("p.csv")), ',');
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0][8], "sd_x_m");
  EXPECT_EQ(c[1].back(), "0");  // the invalid pose kept, flagged
  EXPECT_NEAR(std::stod(c[1][8]), 0.02, 1e-9);
  EXPECT_EQ(c[1][9], "nan");  // no model: NaN
}

TEST(ToolsExport, OptionsAreParsedOrRefusedNamingTheOption) {
  EXPECT_EQ(ex::parseFormats("tum, c3d,tum"), (std::vector<ex::Format>{ex::Format::kTum, ex::Format::kC3d}));
  try {
    ex::parseFormats("c3d,mat");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "--formats");
    EXPECT_NE(std::string(e.what()).find("'mat'"), std::string::npos);
  }
  EXPECT_THROW(ex::parseFormats(""), ConfigError);
  EXPECT_THROW(ex::parseMarkerSource("both"), ConfigError);
  EXPECT_THROW(ex::parseUp("x"), ConfigError);
  EXPECT_EQ(ex::parseUp("y"), ex::Up::kY);
}

TEST(ToolsExport, ASimulatedSessionExportsEveryFormatAndALogWithoutMarkersIsRefused) {
  test::TempDir dir;
  const std::string sim = dir.file("sim.lcmlog"), off = dir.file("off.lcmlog");
  test::writeLog(sim, test::simulated("straight_20m", 4));
  {
    LogReader reader(sim);
    LogWriter writer(off);
    tools::offline::run(reader, writer, loadSessionConfig("").estimator, {});
  }
  ex::Options opt;
  opt.out_dir = dir.file("out");
  const ex::Summary s = ex::run(off, opt);
  EXPECT_EQ(s.channel, channels::kMarkersWorldSmoothed);
  EXPECT_EQ(s.method, Method::kFusedSmoothed);
  EXPECT_DOUBLE_EQ(s.rate_hz, kRateHz);
  EXPECT_EQ(s.markers, sim::Scenario::markerLabels().size());
  EXPECT_EQ(s.lost_frames, 0);
  for (const char* f : {"markers.c3d", "markers.trc", "fused.tum", "fused_smoothed.csv", "ground_truth.tum",
                        "ground_truth.csv", "odom.tum"}) {
    EXPECT_TRUE(std::filesystem::exists(dir.file("out/") + f)) << f;
  }
  // Gait events (core's detector on the exported markers): straight_20m is 28 steps of 0.7 m.
  constexpr int64_t kMinEvents = 20;
  EXPECT_GE(s.foot_strikes, kMinEvents);
  EXPECT_GE(s.foot_offs, kMinEvents);
  EXPECT_LE(std::abs(s.foot_strikes - s.foot_offs), 2);
  {
    ezc3d::c3d c(dir.file("out/markers.c3d"));
    EXPECT_EQ(c.parameters().group("EVENT").parameter("USED").valuesAsInt().at(0), s.foot_strikes + s.foot_offs);
  }
  const std::string text = ex::render(s);
  EXPECT_NE(text.find("markers: MARKERS_WORLD_SMOOTHED (placed with fused_smoothed poses)"), std::string::npos) << text;
  // The simulated log itself has no world markers: a clear error; --markers smoothed on MARKERS_WORLD only, too.
  opt.out_dir = dir.file("out2");
  EXPECT_THROW(ex::run(sim, opt), InputError);
  opt.formats = {ex::Format::kTum};
  EXPECT_NO_THROW(ex::run(sim, opt));  // ground truth alone is a trajectory
  const std::string live = dir.file("live.lcmlog");
  {
    LogReader reader(sim);
    LogWriter writer(live);
    tools::offline::Options no_smooth;
    no_smooth.smooth = false;
    tools::offline::run(reader, writer, loadSessionConfig("").estimator, no_smooth);
  }
  opt.formats = {ex::Format::kTrc};
  opt.markers = ex::MarkerSource::kSmoothed;
  EXPECT_THROW(ex::run(live, opt), ConfigError);
  opt.markers = ex::MarkerSource::kAuto;
  EXPECT_EQ(ex::run(live, opt).channel, channels::kMarkersWorld);
}

TEST(ToolsExport, ASessionLongerThanTheHeadersSixteenBitsSaysItsLengthInLongFrames) {
  constexpr size_t kFrames = 65535 + 465;  // 11 minutes at 100 Hz
  test::TempDir dir;
  std::vector<WorldMarkers> f;
  f.reserve(kFrames);
  for (size_t k = 0; k < kFrames; ++k)
    f.push_back(frame(10 + static_cast<int64_t>(k), {marker("A", 0.001 * static_cast<double>(k), 0, 0)}));
  const ex::MarkerTable t = ex::buildTable(f, channels::kMarkersWorld);
  ex::writeC3d(dir.file("long.c3d"), t, {});
  ezc3d::c3d c(dir.file("long.c3d"));
  ASSERT_EQ(c.data().nbFrames(), kFrames);
  EXPECT_NEAR(c.data().frame(kFrames - 1).points().point(0).x(), static_cast<double>(kFrames - 1), kFloatMm);
  EXPECT_DOUBLE_EQ(c.parameters().group("POINT").parameter("LONG_FRAMES").valuesAsDouble().at(0),
                   static_cast<double>(kFrames));
}

TEST(ToolsExport, WithoutTheFeetsMarkersThereAreNoEventsAndTheSummarySaysWhy) {
  test::TempDir dir;
  const std::string sim = dir.file("sim.lcmlog"), off = dir.file("off.lcmlog");
  test::writeLog(sim, test::simulated("straight_20m", 4));
  {
    LogReader reader(sim);
    LogWriter writer(off);
    tools::offline::run(reader, writer, loadSessionConfig("").estimator, {});
  }
  ex::Options opt;
  opt.out_dir = dir.file("out");
  opt.formats = {ex::Format::kC3d};
  opt.left_foot = {"LHEE", "LTOE"};  // a Plug-in Gait session file on this cart's labels
  const ex::Summary s = ex::run(off, opt);
  EXPECT_EQ(s.foot_strikes + s.foot_offs, 0);
  bool said = false;
  for (const auto& n : s.notes) said = said || n.find("no label of the left foot (LHEE, LTOE)") != std::string::npos;
  EXPECT_TRUE(said);
  ezc3d::c3d c(dir.file("out/markers.c3d"));
  EXPECT_EQ(c.parameters().group("EVENT").parameter("USED").valuesAsInt().at(0), 0);
}
