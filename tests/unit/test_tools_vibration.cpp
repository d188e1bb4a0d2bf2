// mocart-offline with vibration references (docs/vibration_removal.md): a simulated walk past the scene's fiducial
// clusters; the live VIBRATION and the two-sided VIBRATION_SMOOTHED are written, and the check markers STILL_kk
// (never references) stand stiller in MARKERS_WORLD and MARKERS_WORLD_SMOOTHED with the removal on.
#include "test_tools_util.hpp"

#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/sim/scene.hpp"
#include "mocart/sim_events.hpp"
#include "mocart/tools/offline.hpp"

#include <gtest/gtest.h>
#include <mocart/vibration_t.hpp>
#include "mocart/compact_markers.hpp"

#include <cmath>
#include <map>

using namespace mocart;
namespace off = mocart::tools::offline;

namespace {

struct Outcome {
  off::Stats stats;
  std::map<std::string, int64_t> count;
  /// The check markers' x in the world per channel: successive differences (the fast motion; the slow pose error
  /// cancels out of them).
  std::map<std::string, std::vector<double>> still_steps;
  int64_t applied_live = 0, applied_smoothed = 0;
};

double rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? kNaN : std::sqrt(s / static_cast<double>(v.size()));
}

Outcome runOffline(bool enabled) {
  const SessionConfig session = loadSessionConfig("");
  sim::ScenarioConfig sc = scenarioFor("straight_20m", session);
  sim::SceneLayoutOptions lo;
  lo.spacing_m = 6.0;
  const sim::SceneLayout layout = sim::layoutScene(sim::Scenario(sc, 3, 0).path(), lo);
  sc.scene.markers = layout.scene;
  const std::vector<SimEvent> events = simEvents(sim::Scenario(sc, 3, 1700000000000000), kSimAll, 1.0);
  test::TempDir dir;
  const std::string in = dir.file("in.lcmlog"), out = dir.file("out.lcmlog");
  test::writeLog(in, events);
  EstimatorConfig ec = session.estimator;
  ec.fiducials.markers = layout.survey;
  ec.vibration.enabled = enabled;
  Outcome o;
  {
    LogReader reader(in);
    LogWriter writer(out);
    o.stats = off::run(reader, writer, ec, off::Options{});
  }
  std::map<std::string, std::map<std::string, double>> last;  // channel -> label -> last x
  std::map<std::string, std::map<std::string, int64_t>> last_t;
  compact::MarkerChannel live(channels::kMarkersWorld), smoothed(channels::kMarkersWorldSmoothed);
  for (const LogEvent& e : test::readLog(out)) {
    ++o.count[e.channel];
    if (e.channel == channels::kVibration || e.channel == channels::kVibrationSmoothed) {
      const auto v = decode<vibration_t>(e.data.data(), e.data.size());
      EXPECT_TRUE(v.has_value());
      if (v && v->applied) ++(e.channel == channels::kVibration ? o.applied_live : o.applied_smoothed);
      continue;
    }
    compact::MarkerChannel* reader = live.formOf(e.channel) != compact::MarkerChannel::Form::kNone       ? &live
                                     : smoothed.formOf(e.channel) != compact::MarkerChannel::Form::kNone ? &smoothed
                                                                                                         : nullptr;
    if (!reader) continue;
    const std::string ch = reader->legacy();  // the results by MARKERS_WORLD and MARKERS_WORLD_SMOOTHED
    EXPECT_TRUE(reader->feedWorld(e.channel, e.data.data(), e.data.size(), [&](const WorldMarkers& m, int64_t) {
      for (const Marker& k : m.markers) {
        if (k.label.rfind("STILL_", 0) != 0 || !k.visible) continue;
        auto& lt = last_t[ch];
        const auto it = lt.find(k.label);
        // Consecutive frames only (10 ms apart), with the cart moving (the shake scales with speed).
        if (it != lt.end() && m.time_us - it->second == 10000) {
          o.still_steps[ch].push_back(k.p_m.x() - last[ch][k.label]);
        }
        lt[k.label] = m.time_us;
        last[ch][k.label] = k.p_m.x();
      }
    }));
  }
  return o;
}

}  // namespace

TEST(ToolsVibration, OfflineWritesBothEstimatesAndTheCheckMarkersStandStiller) {
  const Outcome on = runOffline(true), off_run = runOffline(false);
  // Live: one VIBRATION per frame with a reference in view, counted; offline: one VIBRATION_SMOOTHED per such
  // frame with a smoothed pose.
  int64_t frames = -1, removed = -1;
  for (const auto& [k, v] : on.stats.counters) {
    if (k == "vibration_frames") frames = v;
    if (k == "vibration_removed") removed = v;
  }
  ASSERT_GT(frames, 500);
  EXPECT_EQ(on.count.at(channels::kVibration), frames);
  EXPECT_EQ(on.applied_live, removed);
  EXPECT_EQ(on.stats.smoothed_vibration, on.count.at(channels::kVibrationSmoothed));
  EXPECT_NEAR(static_cast<double>(on.stats.smoothed_vibration), static_cast<double>(frames), 2.0);
  EXPECT_GT(on.applied_smoothed, on.applied_live) << "the two-sided estimate has no warm-up";
  EXPECT_EQ(off_run.applied_live, 0);
  EXPECT_EQ(off_run.applied_smoothed, 0);
  EXPECT_EQ(off_run.count.at(channels::kVibration), frames) << "estimated and published with the removal off too";
  // The check markers' frame-to-frame motion: the shake's (about 2.27 mm * sqrt(2 (1 - exp(-0.5))) = 2 mm at the
  // walking speed, less while it speeds up) mostly gone: below a third of it with the removal on, live and offline.
  for (const char* ch : {channels::kMarkersWorld, channels::kMarkersWorldSmoothed}) {
    ASSERT_GT(on.still_steps.at(ch).size(), 300u) << ch;
    const double r_on = rms(on.still_steps.at(ch)), r_off = rms(off_run.still_steps.at(ch));
    EXPECT_GT(r_off, 0.5e-3) << ch << ": the simulated shake is not what the test meant";
    EXPECT_LT(r_on, r_off / 3) << ch << ": " << r_on << " m vs " << r_off << " m";
  }
}
