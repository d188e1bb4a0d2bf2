// Eq. 6-8 and the statistics behind the paper's table.
#include "mocart/analysis/metrics.hpp"
#include "mocart/core/geometry.hpp"

#include <gtest/gtest.h>

using namespace mocart;

TEST(Eq6, ForwardErrorIsSignedPercentOfTrueDistance) {
  EXPECT_NEAR(forwardErrorPct(19.24, 20.0), -3.8, 1e-9);
  EXPECT_NEAR(forwardErrorPct(20.54, 20.0), 2.7, 1e-9);
}

TEST(Eq7, ReturnErrorIsEndDistanceOverPathLength) {
  // (1.2, -1.6) from the origin is 2.0 m; over 112 m: 1.7857 %.
  EXPECT_NEAR(returnPositionErrorPct({1.2, -1.6}, {0, 0}, 112.0), 1.785714286, 1e-9);
}

TEST(Eq8, HeadingErrorWrapsAroundFullTurns) {
  EXPECT_NEAR(absHeadingErrorDeg(2 * kPi + deg2rad(10), 2 * kPi), 10.0, 1e-9);
  EXPECT_NEAR(absHeadingErrorDeg(deg2rad(-175), deg2rad(175)), 10.0, 1e-9);
  EXPECT_NEAR(absHeadingErrorDeg(-2 * kPi - deg2rad(1.7), 0.0), 1.7, 1e-9);
}

TEST(Stats, MeanAndSampleStandardDeviation) {
  const Stats s = stats({1.0, 2.0, 3.0, 4.0});
  EXPECT_EQ(s.n, 4);
  EXPECT_NEAR(s.mean, 2.5, 1e-12);
  EXPECT_NEAR(s.sd, 1.290994449, 1e-9);  // sqrt(5/3)
  EXPECT_EQ(stats({}).n, 0);
  EXPECT_EQ(stats({7.0}).sd, 0.0);
}

TEST(Ellipse, TwoSigmaAxesOfAnAxisAlignedCloud) {
  // x in {-2, 2}, y in {-1, 1}: sample variances 16/3 and 4/3.
  const Ellipse e = twoSigmaEllipse({{-2, -1}, {2, -1}, {-2, 1}, {2, 1}});
  EXPECT_NEAR(e.center.norm(), 0.0, 1e-12);
  EXPECT_NEAR(e.semi_major, 2 * std::sqrt(16.0 / 3), 1e-9);
  EXPECT_NEAR(e.semi_minor, 2 * std::sqrt(4.0 / 3), 1e-9);
  EXPECT_NEAR(std::abs(std::cos(e.angle_rad)), 1.0, 1e-9);
}
