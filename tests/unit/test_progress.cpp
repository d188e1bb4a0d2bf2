// Progress lines: the formatting (a pure function), the throttling on a terminal and off it, the silencing by
// MOCART_PROGRESS=0. The clock and the sink are injected: nothing here waits.
#include "mocart/progress.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace mocart;

namespace {

struct Fake {
  double t = 100.0;  // any origin: Progress measures from its construction
  std::vector<std::string> out;
  Progress::Options opts(int tty, int enabled = 1) {
    Progress::Options o;
    o.enabled = enabled;
    o.tty = tty;
    o.now_s = [this] { return t; };
    o.write = [this](const std::string& s) { out.push_back(s); };
    return o;
  }
  std::string all() const {
    std::string s;
    for (const auto& x : out) s += x;
    return s;
  }
};

}  // namespace

TEST(ProgressFormat, KnownTotalWithEstimate) {
  // 12.3 of 29.1 MB after 3.1 s: 42 %, at that rate (29.1 - 12.3) / 12.3 * 3.1 = 4.23 s left, rounded up.
  EXPECT_EQ(progress::formatLine("offline", 12.3, 29.1, 3.1, "MB"),
            "[offline] 42 % (12.3 of 29.1 MB, 3.1 s, ~5 s left)");
  // Whole counts print without decimals.
  EXPECT_EQ(progress::formatLine("eval", 3, 12, 6.0, "logs"), "[eval] 25 % (3 of 12 logs, 6.0 s, ~18 s left)");
}

TEST(ProgressFormat, UnknownTotalHasNoPercentNorEstimate) {
  EXPECT_EQ(progress::formatLine("loginfo", 12.34, 0, 3.06, "MB"), "[loginfo] 12.3 MB, 3.1 s");
  EXPECT_EQ(progress::formatLine("loginfo", 7, -1, 0.5, "events"), "[loginfo] 7 events, 0.5 s");
}

TEST(ProgressFormat, NothingDoneYetHasNoEstimateAndDoneIsClamped) {
  EXPECT_EQ(progress::formatLine("x", 0, 10, 2.0, "s"), "[x] 0 % (0 of 10 s, 2.0 s)");
  // Beyond the total (a log that grew): 100 %, no estimate.
  EXPECT_EQ(progress::formatLine("x", 11, 10, 2.0, ""), "[x] 100 % (11 of 10, 2.0 s)");
}

TEST(ProgressFormat, DurationsInMinutesAndHours) {
  EXPECT_EQ(progress::formatElapsed(70.0), "1 min 10 s");
  EXPECT_EQ(progress::formatElapsed(7500.0), "2 h 5 min");
  EXPECT_EQ(progress::formatElapsed(-3.0), "0.0 s");
  EXPECT_EQ(progress::formatEta(0.2), "~1 s");
  EXPECT_EQ(progress::formatEta(75.0), "~1 min");
  EXPECT_EQ(progress::formatEta(150.0), "~3 min");  // 2.5 min rounds to 3
  EXPECT_EQ(progress::formatEta(4200.0), "~1 h 10 min");
  // The build's line: 120 of 235 after 70 s -> 67 s left.
  EXPECT_EQ(progress::formatLine("build", 120, 235, 70.0, ""), "[build] 51 % (120 of 235, 1 min 10 s, ~1 min left)");
}

TEST(ProgressFormat, DoneLine) {
  EXPECT_EQ(progress::formatDone("offline", 29.1, 29.1, 3.4, "MB"), "[offline] done: 29.1 MB in 3.4 s");
  EXPECT_EQ(progress::formatDone("eval", 12, 12, 61.0, "logs"), "[eval] done: 12 logs in 1 min 1 s");
}

TEST(ProgressEnv, OnlyZeroSilences) {
  EXPECT_TRUE(progress::enabledBy(nullptr));
  EXPECT_TRUE(progress::enabledBy("1"));
  EXPECT_TRUE(progress::enabledBy(""));
  EXPECT_FALSE(progress::enabledBy("0"));
  EXPECT_TRUE(progress::alwaysFinalBy("1"));
  EXPECT_FALSE(progress::alwaysFinalBy(nullptr));
  EXPECT_FALSE(progress::alwaysFinalBy("2"));
}

TEST(Progress, TerminalRedrawsAtMostEveryHalfSecond) {
  Fake f;
  Progress p("offline", 10, "MB", f.opts(1));
  f.t += 0.2;
  p.update(1);  // too early: nothing
  EXPECT_TRUE(f.out.empty());
  f.t += 0.4;  // 0.6 s
  p.update(2);
  ASSERT_EQ(f.out.size(), 1u);
  EXPECT_EQ(f.out[0].front(), '\r');
  EXPECT_EQ(f.out[0].find('\n'), std::string::npos);  // redrawn in place, no newline
  f.t += 0.3;                                         // 0.3 s after the last draw: nothing
  p.update(3);
  EXPECT_EQ(f.out.size(), 1u);
  f.t += 0.3;
  p.update(4);
  EXPECT_EQ(f.out.size(), 2u);
  p.finish(10);
  ASSERT_EQ(f.out.size(), 3u);
  EXPECT_EQ(f.out[2].rfind("\r[offline] done: 10 MB in 1.2 s", 0), 0u) << f.out[2];
  EXPECT_EQ(f.out[2].back(), '\n');
  p.finish();  // once only
  EXPECT_EQ(f.out.size(), 3u);
}

TEST(Progress, TerminalPadsOverALongerLine) {
  Fake f;
  Progress p("x", 0, "events", f.opts(1));
  f.t += 1;
  p.update(123456);  // "[x] 123456 events, 1.0 s"
  f.t += 1;
  p.update(1);  // "[x] 1 events, 2.0 s": 5 characters shorter, padded
  ASSERT_EQ(f.out.size(), 2u);
  EXPECT_EQ(f.out[1].size(), f.out[0].size());
  EXPECT_EQ(f.out[1].substr(f.out[1].size() - 5), "     ");
}

TEST(Progress, PipeGetsALineEveryFiveSeconds) {
  Fake f;
  Progress p("simlog", 100, "s", f.opts(0));
  const double t0 = f.t;
  for (int i = 1; i <= 49; ++i) {  // 4.9 s in steps of 0.1 s: nothing yet
    f.t = t0 + i * 0.1;
    p.update(i);
  }
  EXPECT_TRUE(f.out.empty());
  for (int i = 50; i <= 120; ++i) {  // up to 12.0 s: lines at 5 s and 10 s
    f.t = t0 + i * 0.1;
    p.update(i);
  }
  ASSERT_EQ(f.out.size(), 2u);
  for (const auto& l : f.out) {
    EXPECT_EQ(l.find('\r'), std::string::npos);
    EXPECT_EQ(l.back(), '\n');
  }
  EXPECT_EQ(f.out[0].rfind("[simlog] 50 % (50 of 100 s, 5.0 s", 0), 0u) << f.out[0];
}

TEST(Progress, SilencedPrintsNothingEvenAtFinish) {
  Fake f;
  {
    Progress p("offline", 10, "MB", f.opts(1, /*enabled=*/0));
    for (int i = 0; i < 20; ++i) {
      f.t += 1;
      p.update(i);
    }
    p.finish(10);
  }
  EXPECT_TRUE(f.out.empty()) << f.all();
}

TEST(Progress, QuickCommandsStayQuiet) {
  Fake f;
  Progress p("eval", 1, "logs", f.opts(0));
  f.t += 0.4;
  p.update(1);
  p.finish();  // under a second and nothing shown: no line
  EXPECT_TRUE(f.out.empty()) << f.all();
  Fake g;
  Progress q("eval", 1, "logs", g.opts(0));
  g.t += 1.5;
  q.finish(1);  // took longer than a second: the final line
  ASSERT_EQ(g.out.size(), 1u);
  EXPECT_EQ(g.out[0], "[eval] done: 1 logs in 1.5 s\n");
}

TEST(Progress, UnfinishedRedrawnLineIsEndedByTheDestructor) {
  Fake f;
  {
    Progress p("x", 10, "", f.opts(1));
    f.t += 1;
    p.update(5);
  }  // an exception left the loop: the next message starts on its own line
  ASSERT_EQ(f.out.size(), 2u);
  EXPECT_EQ(f.out[1], "\n");
}

TEST(Progress, EnvironmentZeroSilencesTheDefault) {
  ::setenv("MOCART_PROGRESS", "0", 1);
  Fake f;
  auto o = f.opts(0);
  o.enabled = -1;  // from the environment
  {
    Progress p("x", 1, "", o);
    f.t += 10;
    p.update(1);
    p.finish();
  }
  ::setenv("MOCART_PROGRESS", "1", 1);
  {
    Progress p("x", 1, "", o);
    f.t += 0.1;
    p.finish(1);  // quick, but MOCART_PROGRESS=1 asks for the final line
  }
  ::unsetenv("MOCART_PROGRESS");
  ASSERT_EQ(f.out.size(), 1u) << f.all();
  EXPECT_EQ(f.out[0], "[x] done: 1 in 0.1 s\n");
  f.out.clear();
  Progress q("x", 1, "", o);
  f.t += 10;
  q.update(1);
  EXPECT_EQ(f.out.size(), 1u);
}
