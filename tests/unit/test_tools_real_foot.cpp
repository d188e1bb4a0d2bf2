// The foot-referenced method on real recorded feet (tools/lib real_foot.hpp): the treadmill belt, the C3D walks with
// the cart still, the stance phases against the files' gait events. Reference-only data is read from the shared data
// folder; the tests skip without it.
#include "mocart/tools/real_foot.hpp"
#include "test_tools_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace mocart;
using namespace mocart::tools;

namespace {
const real_data::Figure* find(const real_data::Section& s, const std::string& dataset, const std::string& metric) {
  for (const auto& f : s.figures) {
    if (f.dataset == dataset && f.metric == metric) return &f;
  }
  return nullptr;
}
// The stance foot is still in the world: seen from a still cart the estimate stays near zero while the subject walks
// about 2 m. A method that followed the swing foot would report metres; one that measured rolling or landing feet
// several cm (Eq. 1-2 raw: 6.2 cm and 10.5 cm on these files; the planted-foot filter: 0.5 and 0.7 cm).
constexpr double kStillCartBoundM = 0.02;
constexpr double kStillCartBoundPct = 1.0;  // of the distance walked
}  // namespace

TEST(RealFoot, TheTreadmillBeltSpeedIsWithinTwoPercentLiveAndSmoothed) {
  const std::string dir = test::sharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "no shared data folder: the treadmill TRC is reference-only data";
  const auto sec = real_foot::footOnRealFeet(dir);
  const std::string trc = "trc/subject01_walk1_treadmill_walk.trc";
  // The belt speed measured independently from the stance feet: 1.118 m/s. The recording starts mid-stride (no
  // standstill): the filter starts on the first consistent planted-foot measurements.
  for (const char* metric : {"belt speed, live filter", "belt speed, smoothed"}) {
    const real_data::Figure* f = find(sec, trc, metric);
    ASSERT_NE(f, nullptr) << metric;
    EXPECT_NEAR(f->reference, real_foot::kTreadmillBeltMps, 1e-12);
    EXPECT_NEAR(f->value / f->reference, 1.0, 0.02) << metric << ": " << f->value << " m/s";
  }
}

// Running on real feet (no standstill, flight phases, stances of 0.2 s at 100 Hz): the filter starts in the first
// stance and both it and the smoother measure the belt. Achieved (mocart-eval --real-data): rajagopal 3.788 m/s live
// and smoothed (-0.3 % of its 3.8 m/s belt, itself good to about 2 %); the held-out RBDS runner at 150 Hz, which
// nothing was fitted to, 3.507 m/s (+0.2 % of the nominal 3.5). kRunningTolerance: the figures move by up to 0.8 %
// when the two running thresholds (flight_settle_stance_fraction, roll_max_spread_speed_fraction) change by a
// sixth to a half, so a regression of a per cent or more fails.
TEST(RealFoot, TheRunningBeltSpeedsAreMeasuredLiveAndSmoothed) {
  const std::string dir = test::sharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "no shared data folder: the running recordings are not in the repository";
  const auto sec = real_foot::footOnRealFeet(dir);
  constexpr double kRunningTolerance = 0.01;  // of the achieved figure
  struct Expected {
    const char* dataset;
    double belt_mps, achieved_mps, start_before_s;
  };
  for (const Expected e :
       {Expected{"trc/rajagopal_run_treadmill.trc", real_foot::kRunningBeltMps, 3.788, 0.35},
        Expected{"c3d/fukuchi_RBDS001_run_treadmill_3p5.c3d", real_foot::kHeldOutRunningBeltMps, 3.507, 0.10}}) {
    for (const char* metric : {"belt speed, live filter", "belt speed, smoothed"}) {
      const real_data::Figure* f = find(sec, e.dataset, metric);
      ASSERT_NE(f, nullptr) << e.dataset << " " << metric;
      EXPECT_NEAR(f->reference, e.belt_mps, 1e-12);
      std::printf("[real_foot] %s %s: %.3f m/s (%+.2f %% of %.3f)\n", e.dataset, metric, f->value,
                  100 * (f->value / f->reference - 1), f->reference);
      EXPECT_NEAR(f->value / e.achieved_mps, 1.0, kRunningTolerance) << e.dataset << " " << metric;
      EXPECT_NEAR(f->value / f->reference, 1.0, 0.03) << e.dataset << " " << metric;
      // The filter's start (in the note): within the first stance, not at the end of the file.
      const size_t at = f->note.find("filter's start (");
      ASSERT_NE(at, std::string::npos);
      EXPECT_LT(std::stod(f->note.substr(at + 16)), e.start_before_s) << e.dataset;
    }
  }
}

TEST(RealFoot, TheC3dWalksSeenFromAStillCartStayNearZero) {
  const std::string dir = test::sharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "no shared data folder";
  const auto sec = real_foot::footOnRealFeet(dir);
  for (const std::string dataset : {"c3d/Qualisys.c3d", "c3d/walk.c3d.zip"}) {
    for (const char* metric : {"apparent cart motion, live filter", "apparent cart motion, smoothed"}) {
      const real_data::Figure* f = find(sec, dataset, metric);
      if (!f) {
        ADD_FAILURE() << dataset << " " << metric
                      << " missing; skipped: " << (sec.skipped.empty() ? "" : sec.skipped.front());
        continue;
      }
      EXPECT_LT(std::abs(f->value), kStillCartBoundM) << dataset << " " << metric;
      // The note states the distance walked; the bound as a fraction of it:
      const size_t at = f->note.find("walked ");
      ASSERT_NE(at, std::string::npos);
      const double walked = std::stod(f->note.substr(at + 7));
      EXPECT_GT(walked, 1.5) << dataset;
      EXPECT_LT(100 * std::abs(f->value) / walked, kStillCartBoundPct) << dataset << " " << metric;
    }
  }
}

// The gait events detected (analysis/gait.hpp, the foot velocity algorithm) and, before it, the stance phases of the
// foot-referenced method (a foot's lowest marker crossing the stance height) against the foot strikes and foot offs
// stored in the files' EVENT groups.
TEST(RealFoot, TheDetectedGaitEventsMatchTheStoredGaitEvents) {
  const std::string dir = test::sharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "no shared data folder";
  const auto sec = real_foot::footOnRealFeet(dir);
  // The gait detector: within kGaitMeanMs on average, kGaitMaxMs at worst (measured: 3-9 ms and 8-15 ms; two frames at
  // 100 Hz).
  constexpr double kGaitMeanMs = 12.0, kGaitMaxMs = 20.0;
  // The stance logic (before): a tenth of a stride on average, 0.15 s at worst.
  constexpr double kStanceMeanMs = 120.0, kStanceMaxMs = 150.0;
  for (const std::string dataset : {"c3d/Qualisys.c3d", "c3d/walk.c3d.zip"}) {
    for (const std::string kind : {"foot strike", "foot off"}) {
      for (const std::string which : {"", ", stance logic"}) {
        const real_data::Figure* mean = find(sec, dataset, kind + " timing, mean |error|" + which);
        const real_data::Figure* max = find(sec, dataset, kind + " timing, largest |error|" + which);
        ASSERT_TRUE(mean && max) << dataset << " " << kind << which;
        // Every stored event inside the recording is matched by a detection of the same foot within 0.25 s ...
        const std::string matched = mean->note.substr(0, mean->note.find(" stored"));
        const int n = std::stoi(matched), of = std::stoi(matched.substr(matched.find("of ") + 3));
        EXPECT_GE(of, 3) << dataset << " " << kind;
        EXPECT_EQ(n, of) << dataset << " " << kind << which << ": " << mean->note;
        std::printf("[real_foot] %s %s%s: mean %.1f ms, largest %.1f ms (%d events)\n", dataset.c_str(), kind.c_str(),
                    which.c_str(), mean->value, max->value, of);
        EXPECT_LT(mean->value, which.empty() ? kGaitMeanMs : kStanceMeanMs) << dataset << " " << kind << which;
        EXPECT_LT(max->value, which.empty() ? kGaitMaxMs : kStanceMaxMs) << dataset << " " << kind << which;
      }
    }
  }
}

TEST(RealFoot, AbsentFilesAreSkippedLines) {
  test::TempDir empty;
  const auto sec = real_foot::footOnRealFeet(empty.file(""));
  EXPECT_TRUE(sec.figures.empty());
  ASSERT_EQ(sec.skipped.size(), 5u);
  EXPECT_NE(sec.skipped[0].find("subject01_walk1_treadmill_walk.trc"), std::string::npos);
  EXPECT_NE(sec.skipped[1].find("rajagopal_run_treadmill.trc"), std::string::npos);
  EXPECT_NE(sec.skipped[2].find("fukuchi_RBDS001_run_treadmill_3p5.c3d"), std::string::npos);
  EXPECT_NE(sec.skipped[3].find("Qualisys.c3d"), std::string::npos);
  EXPECT_NE(sec.skipped[4].find("walk.c3d.zip"), std::string::npos);
}
