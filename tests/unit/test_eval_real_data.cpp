// The report's real-data sections: every figure with its reference and error, every skipped dataset named.
#include "mocart/reporting/real_data_report.hpp"

#include <gtest/gtest.h>

namespace mocart::eval {
namespace {

using tools::real_data::Figure;
using tools::real_data::Section;

std::vector<Section> sample() {
  Section s;
  s.title = "Foot-referenced on real feet";
  Figure f;
  f.dataset = "trc/treadmill.trc";
  f.metric = "belt speed";
  f.method = "foot";
  f.value = 1.1;
  f.reference = 1.118;
  f.unit = "m/s";
  f.note = "from the stance feet";
  s.figures.push_back(f);
  Figure g = f;
  g.metric = "still cart";
  g.reference = std::numeric_limits<double>::quiet_NaN();
  g.value = 0.0123;
  s.figures.push_back(g);
  Figure e = f;
  e.metric = "end error";
  e.value = 0.5;
  e.reference = 0.0;  // the figure is itself an error: no error of it
  s.figures.push_back(e);
  s.skipped.push_back("c3d/walk.c3d.zip: not found in /nowhere");
  return {s};
}

TEST(RealDataReport, MarkdownHasEveryFigureItsErrorAndTheSkippedLines) {
  const std::string md = realDataMarkdown(sample());
  EXPECT_NE(md.find("### Foot-referenced on real feet"), std::string::npos);
  // 1.1 against 1.118: -0.018, -1.61 % of the reference.
  EXPECT_NE(md.find("| trc/treadmill.trc | belt speed | foot | 1.100 | 1.118 | -0.0180 (-1.61 %) | m/s |"),
            std::string::npos)
      << md;
  // No reference: no error.
  EXPECT_NE(md.find("| still cart | foot | 0.0123 | - | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("| end error | foot | 0.5000 | 0.0000 | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("- skipped: c3d/walk.c3d.zip: not found in /nowhere"), std::string::npos);
}

TEST(RealDataReport, TextAndJsonCarryTheSameFigures) {
  const std::string txt = realDataText(sample());
  EXPECT_NE(txt.find("trc/treadmill.trc: belt speed [foot] 1.100 m/s (reference 1.118, error -0.0180 (-1.61 %))"),
            std::string::npos)
      << txt;
  EXPECT_NE(txt.find("skipped: c3d/walk.c3d.zip"), std::string::npos);
  const nlohmann::json j = realDataJson(sample());
  ASSERT_EQ(j.size(), 1u);
  EXPECT_DOUBLE_EQ(j[0]["figures"][0]["value"].get<double>(), 1.1);
  EXPECT_TRUE(j[0]["figures"][1]["reference"].is_null());
  EXPECT_EQ(j[0]["skipped"][0], "c3d/walk.c3d.zip: not found in /nowhere");
}

}  // namespace
}  // namespace mocart::eval
