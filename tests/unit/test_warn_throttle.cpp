// The rate-limited warnings (bus/include/mocart/warn_throttle.hpp): a flood gives a few lines and a summary a second.
#include "mocart/warn_throttle.hpp"

#include <gtest/gtest.h>

using mocart::WarnThrottle;

TEST(WarnThrottle, AFloodGivesTheFirstFewThenOneSummaryAPeriod) {
  WarnThrottle w(5, 1'000'000, 10'000'000);
  int shown = 0;
  int64_t summarised = 0, summaries = 0;
  // 100,000 occurrences over 10 s (10 kHz), the summary asked for at every one of them.
  for (int64_t i = 0; i < 100'000; ++i) {
    const int64_t now = i * 100;
    if (w.allow(now)) ++shown;
    if (const int64_t n = w.takeSummary(now)) summarised += n, ++summaries;
  }
  const int64_t last = w.takeSummary(INT64_MAX);
  EXPECT_EQ(shown, 5);
  EXPECT_EQ(summarised + last, 100'000 - 5);  // every one not shown is in a summary
  EXPECT_EQ(summaries, 9);                    // one a second after the burst, over 10 s
  EXPECT_GT(last, 0);                         // the rest, when asked at the end
}

TEST(WarnThrottle, AfterAQuietSpellTheNextAreShownAgain) {
  WarnThrottle w(2, 1'000'000, 10'000'000);
  EXPECT_TRUE(w.allow(0));
  EXPECT_TRUE(w.allow(1));
  EXPECT_FALSE(w.allow(2));
  EXPECT_EQ(w.takeSummary(1'000'002), 1);
  EXPECT_FALSE(w.allow(3'000'000));        // 3 s later: not quiet long enough
  EXPECT_EQ(w.takeSummary(3'000'000), 1);  // a period since the last summary: due at once
  EXPECT_TRUE(w.allow(14'000'000));        // 11 s without one: shown again
  EXPECT_EQ(w.takeSummary(INT64_MAX), 0);  // nothing left to summarise
}
