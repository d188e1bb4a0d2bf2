// The report links every figure (mocart/reporting/report_figures.hpp): links found, unlinked PNGs appended with a
// caption, the Figures index after the title, idempotent, and the folder scan.
#include "mocart/reporting/report_figures.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace mocart::tools::report_figures;

namespace {
size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}
}  // namespace

TEST(ReportFigures, FindsImagesAndLinksToPngsOnly) {
  const std::string md =
      "# T\n\ntext ![Allan deviation](allan_deviation.png) and [the table](calibration.md), "
      "[a plot](./cart/x.png \"title\"), ![abs](/tmp/abs.png) ![web](http://e.org/w.png)\n\n"
      "![](trajectory_straight_0.png)\n\nagain [trajectories](trajectory_straight_0.png)\n";
  const auto f = linkedFigures(md);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0].file, "allan_deviation.png");
  EXPECT_EQ(f[0].caption, "Allan deviation");
  EXPECT_EQ(f[1].file, "cart/x.png");
  EXPECT_EQ(f[1].caption, "a plot");
  EXPECT_EQ(f[2].file, "trajectory_straight_0.png");
  EXPECT_EQ(f[2].caption, "trajectories");  // the first caption that is not empty
}

TEST(ReportFigures, CaptionsFromMocartsFileNames) {
  EXPECT_EQ(captionFor("trajectory_live_closed_cw_0.png"),
            "Trajectories of every method against ground truth (live session, closed, clockwise, #1)");
  EXPECT_EQ(captionFor("distance_error_closed_ccw_1.png"),
            "Distance error of every method over time (closed, counter-clockwise, #2)");
  EXPECT_EQ(captionFor("cart/drill_timeline.png"), "Drill timeline (cart/)");
  EXPECT_NE(captionFor("return_errors.png").find("2-sigma"), std::string::npos);
}

TEST(ReportFigures, UnlinkedAppendedAndIndexedAfterTheTitle) {
  const std::string md = "# Report\n\n## Results\n\n![Trajectories, seed 1](trajectory_straight_0.png)\n";
  const std::string out =
      indexFigures(md, {"allan_deviation.png", "trajectory_straight_0.png"}, {{"allan_deviation.png", "Allan"}});
  // The index comes right after the title, before the first section.
  const size_t idx = out.find("## Figures");
  ASSERT_NE(idx, std::string::npos);
  EXPECT_EQ(out.rfind("# Report\n\n", 0), 0u) << out;
  EXPECT_LT(idx, out.find("## Results"));
  EXPECT_NE(out.find("1. [Trajectories, seed 1](trajectory_straight_0.png)"), std::string::npos) << out;
  EXPECT_NE(out.find("2. [Allan](allan_deviation.png)"), std::string::npos) << out;
  // The unlinked one is shown at the end, with its caption.
  EXPECT_NE(out.find("## Other figures"), std::string::npos);
  EXPECT_NE(out.find("![Allan](allan_deviation.png)\n\n*Allan*"), std::string::npos) << out;
  // Linked once: every section kept.
  EXPECT_NE(out.find("## Results\n\n![Trajectories, seed 1](trajectory_straight_0.png)"), std::string::npos);
}

TEST(ReportFigures, IndexingTwiceChangesNothing) {
  const std::string md = "# R\n\n## A\n\n![a](a.png)\n";
  const std::string once = indexFigures(md, {"a.png", "b.png"});
  const std::string twice = indexFigures(once, {"a.png", "b.png"});
  EXPECT_EQ(once, twice);
  EXPECT_EQ(count(twice, "## Figures"), 1u);
  EXPECT_EQ(count(twice, "## Other figures"), 1u);
}

TEST(ReportFigures, NoTitleAndNoFigures) {
  const std::string out = indexFigures("some text\n", {});
  EXPECT_EQ(out.rfind("<!-- figures", 0), 0u) << out;
  EXPECT_NE(out.find("No figures."), std::string::npos);
  EXPECT_NE(out.find("some text\n"), std::string::npos);
}

TEST(ReportFigures, FolderScanAndRewrite) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("mocart_figs_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "cart");
  for (const char* f : {"b.png", "a.PNG", "cart/c.png", "notes.txt"}) std::ofstream(dir / f) << "x";
  EXPECT_EQ(findPngs(dir.string()), (std::vector<std::string>{"a.PNG", "b.png", "cart/c.png"}));
  std::ofstream(dir / "report.md") << "# R\n\n![the b figure](b.png)\n";
  EXPECT_EQ(indexReport(dir.string()), 3);
  std::ifstream in(dir / "report.md");
  std::stringstream ss;
  ss << in.rdbuf();
  const auto linked = linkedFigures(ss.str());
  EXPECT_EQ(linked.size(), 3u);
  EXPECT_NE(ss.str().find("](cart/c.png)"), std::string::npos);
  fs::remove_all(dir);
  EXPECT_THROW(indexReport(dir.string()), std::runtime_error);  // no report.md there
}
