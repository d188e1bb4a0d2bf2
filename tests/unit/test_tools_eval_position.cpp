// mocart-eval's position error along the path: evo_ape's time association (the sparser series drives, nearest
// within 10 ms, an earlier sample on a tie) and the RMS / end-point error over the pairs.
#include "evaluation.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace mocart;
namespace me = mocart::eval;

namespace {
constexpr int64_t kMaxDiffUs = 10000;  // evo's default max_diff, 0.01 s
using Pairs = std::vector<std::pair<size_t, size_t>>;
}  // namespace

TEST(EvalPosition, TheSparserSeriesDrivesAndTakesTheNearestWithinTenMs) {
  const std::vector<int64_t> truth{0, 10000, 20000, 30000, 40000};
  // Poses sparser: each pose takes the nearest truth; 31000 -> 30000; 58000 is 18 ms from 40000: no pair.
  EXPECT_EQ(me::associate(truth, {1000, 31000, 58000}, kMaxDiffUs), (Pairs{{0, 0}, {3, 1}}));
  // Truth sparser: each truth sample takes the nearest pose.
  const std::vector<int64_t> poses{0, 4000, 6000, 9000, 12000, 19000, 26000, 31000};
  EXPECT_EQ(me::associate({5000, 25000}, poses, kMaxDiffUs), (Pairs{{0, 1}, {1, 6}}));
  // A tie (5000 is 5 ms from 0 and from 10000): the earlier one, as evo's searchsorted rule picks.
  EXPECT_EQ(me::associate(truth, {5000}, kMaxDiffUs), (Pairs{{0, 0}}));
  // Equal sizes: b (the estimate) drives.
  EXPECT_EQ(me::associate({0, 100000}, {2000, 99000}, kMaxDiffUs), (Pairs{{0, 0}, {1, 1}}));
  EXPECT_TRUE(me::associate({}, {1}, kMaxDiffUs).empty());
}

TEST(EvalPosition, RmsAndEndPointErrorOverTheValidPosesAgainstGroundTruth) {
  me::SessionData d;
  d.path_kind = "straight";
  constexpr int kN = 11;
  constexpr double kOffsetM = 0.03;  // every valid pose 3 cm to the left of the truth ...
  constexpr double kEndM = 0.04;     // ... but the last, 4 cm ahead
  for (int i = 0; i < kN; ++i) {
    const int64_t t = i * 100000;
    d.truth.push_back({t, 0.1 * i, 0.0, 0.0, 0.1 * i, 1.0});
    CartPose p;
    p.time_us = t;
    p.method = Method::kOdom;
    p.valid = i >= 2;  // two invalid poses at the start: not scored
    p.x_m = 0.1 * i + (i == kN - 1 ? kEndM : 0.0);
    p.y_m = i == kN - 1 ? 0.0 : kOffsetM;
    p.distance_m = p.x_m;
    d.poses[Method::kOdom].push_back(p);
  }
  const me::SessionResult r = me::evaluate(d, {});
  ASSERT_EQ(r.methods.size(), 1u);
  const me::MethodResult& m = r.methods[0];
  EXPECT_EQ(m.aligned_pairs, kN - 2);
  const double rms = std::sqrt(((kN - 3) * kOffsetM * kOffsetM + kEndM * kEndM) / (kN - 2));
  EXPECT_NEAR(m.rms_position_err_m, rms, 1e-12);
  EXPECT_NEAR(m.end_point_err_m, kEndM, 1e-12);
  d.truth.clear();  // no ground truth: no position error
  EXPECT_TRUE(std::isnan(me::evaluate(d, {}).methods[0].rms_position_err_m));
}
