// mocart-eval's position error along the path: evo_ape's time association (the sparser series drives, nearest
// within 10 ms, an earlier sample on a tie), the RMS / end-point error over the pairs, and the consistency of the
// poses' covariance with their error.
#include "mocart/analysis/evaluation.hpp"
#include "mocart/core/geometry.hpp"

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

TEST(EvalPosition, ConsistencyCountsTheErrorAgainstEachPosesOwnCovariance) {
  // 1000 poses along x, each with an (x, y, yaw) covariance of s.d. 0.1 m, 0.1 m, 0.01 rad and a position error
  // drawn from it (a fixed pseudo-random sequence): the fraction inside the 2-sigma ellipse is near the Gaussian's
  // 86.5 %, the NEES / 3 near 1. The same errors against a covariance 10 times too small: almost none inside.
  constexpr int kN = 1000;
  constexpr double kSd = 0.1, kYawSd = 0.01;
  std::vector<me::TruthPoint> truth;
  std::vector<CartPose> poses, tight;
  uint64_t state = 12345;
  auto gauss = [&] {  // Box-Muller on a 64-bit LCG: reproducible, no library's generator
    auto u = [&] {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      return (static_cast<double>(state >> 11) + 0.5) / 9007199254740992.0;
    };
    return std::sqrt(-2.0 * std::log(u())) * std::cos(2.0 * kPi * u());
  };
  for (int i = 0; i < kN; ++i) {
    const int64_t t = i * 10000;
    truth.push_back({t, 0.01 * i, 0.0, 0.0, 0.01 * i, 1.0});
    CartPose p;
    p.time_us = t;
    p.valid = true;
    p.x_m = 0.01 * i + kSd * gauss();
    p.y_m = kSd * gauss();
    p.yaw_rad = kYawSd * gauss();
    p.covariance = {kSd * kSd, 0, 0, 0, kSd * kSd, 0, 0, 0, kYawSd * kYawSd};
    poses.push_back(p);
    for (double& c : p.covariance) c *= 0.01;
    tight.push_back(p);
  }
  const me::Consistency c = me::pathErrors(poses, truth).consistency;
  EXPECT_EQ(c.pairs, kN);
  EXPECT_NEAR(c.inside_2sigma, 1.0 - std::exp(-2.0), 0.03);  // 86.5 %: chi-square with 2 degrees of freedom
  EXPECT_NEAR(c.nees_per_dim, 1.0, 0.1);
  EXPECT_NEAR(c.median_sigma, std::sqrt(2.0 * std::log(2.0)), 0.1);  // the Rayleigh median, 1.18
  EXPECT_NEAR(c.reference_timing_sd_s, 0.0, 1e-9);  // steady stamps: the reference's timing adds nothing
  EXPECT_EQ(c.inside_2sigma_ref, c.inside_2sigma);
  const me::Consistency t = me::pathErrors(tight, truth).consistency;
  EXPECT_LT(t.inside_2sigma, 0.05);
  EXPECT_NEAR(t.nees_per_dim, 100.0, 10.0);
  // A pose without a covariance (NaN, the paper's methods) is not counted.
  for (CartPose& p : poses) p.covariance.fill(kNaN);
  EXPECT_EQ(me::pathErrors(poses, truth).consistency.pairs, 0);
}

TEST(EvalPosition, ABurstyReferenceHasATimingUncertaintyFromItsOwnStamps) {
  // Steady 10 ms stamps: 0. Samples delivered in bursts of 10 every 100 ms (each burst stamped within 1 ms): the RMS
  // distance of the stamps from a steady line is about 29 ms (a uniform spread over a 100 ms sawtooth: 100 / sqrt(12)).
  std::vector<me::TruthPoint> steady, bursty;
  for (int i = 0; i < 1000; ++i) {
    steady.push_back({i * 10000, 0, 0, 0, 0, 0});
    bursty.push_back({(i / 10) * 100000 + (i % 10) * 100, 0, 0, 0, 0, 0});
  }
  EXPECT_NEAR(me::referenceTimingSd(steady), 0.0, 1e-9);
  EXPECT_NEAR(me::referenceTimingSd(bursty), 0.1 / std::sqrt(12.0), 0.003);
}
