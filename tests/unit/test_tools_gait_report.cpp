// The gait section's logic (tools/lib gait_report.hpp): the truth's footfalls from GROUND_TRUTH's stance flags and
// exact markers against the simulation's own list, the table, the per-session line and the CSV.
#include "mocart/tools/gait_report.hpp"
#include "test_tools_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

using namespace mocart;
using namespace mocart::tools;

namespace {

std::vector<WorldMarkers> worldOf(const std::vector<sim::TruthSample>& truth) {
  std::vector<WorldMarkers> out;
  for (const sim::TruthSample& s : truth) {
    WorldMarkers w;
    w.time_us = s.time_us;
    w.markers = s.markers;
    out.push_back(w);
  }
  return out;
}

}  // namespace

// GROUND_TRUTH (100 Hz) carries the model's stance flags: the contacts and lift-offs it gives are the model's own to
// within a truth sample, the footprints its planted heels to within the slip (2.5 cm mean, mostly before the foot
// plants).
TEST(GaitReport, TruthFootfallsFromGroundTruthAreTheSimulationsOwn) {
  const sim::Scenario sc(sim::namedScenario("straight_20m"), 7, 0);
  const std::vector<gait::Footfall> got = gait_report::truthFootfalls(sc.truth(), gait_report::defaultFeet());
  const std::vector<sim::TrueFootfall> want = sc.footfalls();
  ASSERT_EQ(got.size(), want.size());
  constexpr double kSampleS = 0.01, kFootprintM = 0.02;
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(static_cast<int>(got[i].foot), want[i].side) << i;
    EXPECT_NEAR(static_cast<double>(got[i].strike_us) * 1e-6, want[i].contact_s, kSampleS) << i;
    if (want[i].lift_s >= 0 && got[i].off_us >= 0) {
      EXPECT_NEAR(static_cast<double>(got[i].off_us) * 1e-6, want[i].lift_s, kSampleS) << i;
    }
    EXPECT_LT((got[i].heel_m - want[i].heel_m).norm(), kFootprintM) << i;
  }
}

TEST(GaitReport, TableLineAndCsvOfASimulatedWalk) {
  const sim::Scenario sc(sim::namedScenario("straight_20m"), 7, 0);
  const auto truth = sc.truth();
  const gait_report::SessionGait g = gait_report::analyse("walk", {}, worldOf(truth), truth);
  EXPECT_EQ(g.source, "MARKERS_WORLD");  // no smoothed markers: the live ones
  ASSERT_GT(g.strides.size(), 20u);      // 20 m in 1.4 m strides, both feet
  ASSERT_TRUE(g.has_truth);
  const std::string table = gait_report::tableMarkdown(g);
  for (const gait::MetricInfo& m : gait::metrics())
    EXPECT_NE(table.find(std::string("| ") + m.name + " |"), std::string::npos) << m.name;
  EXPECT_NE(table.find("truth (both)"), std::string::npos);
  const std::string line = gait_report::sessionsMarkdown({g});
  EXPECT_NE(line.find("| walk | MARKERS_WORLD |"), std::string::npos) << line;
  test::TempDir dir;
  const std::string csv = dir.file("gait_walk.csv");
  gait_report::writeCsv(g, csv);
  std::ifstream f(csv);
  std::string header, row;
  std::getline(f, header);
  EXPECT_EQ(header.rfind("source,foot,start_s,end_s,distance_m,step_length_m,", 0), 0u) << header;
  size_t detected = 0, truths = 0;
  while (std::getline(f, row)) (row.rfind("detected,", 0) == 0 ? detected : truths)++;
  EXPECT_EQ(detected, g.strides.size());
  EXPECT_EQ(truths, g.truth.size());
  // Smoothed markers are preferred when the log has them.
  EXPECT_EQ(gait_report::analyse("walk", worldOf(truth), {}, {}).source, "MARKERS_WORLD_SMOOTHED");
  EXPECT_EQ(gait_report::analyse("none", {}, {}, {}).strides.size(), 0u);
}
