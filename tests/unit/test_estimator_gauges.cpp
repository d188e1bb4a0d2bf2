// The estimator's gauges for STATUS (EstimationMethod::gauges): the stance foot and the gyro bias's state, which
// mocart-top shows. They are state, not counts, and must follow the session: the stance foot the simulation's truth,
// the bias state the standstill at the start.
#include "mocart/core/estimator.hpp"
#include "mocart/core/foot_reference.hpp"
#include "mocart/sim/scenario.hpp"

#include "test_sim_inputs.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <variant>

using namespace mocart;

namespace {

std::map<std::string, int64_t> gauges(const Estimator& e) {
  std::map<std::string, int64_t> m;
  for (const auto& [k, v] : e.methodGauges()) m[k] = v;
  return m;
}

constexpr int64_t kStart = 1'700'000'000'000'000;

}  // namespace

TEST(EstimatorGauges, EveryMethodReportsItsStateByName) {
  Estimator est{EstimatorConfig{}};
  const auto g = gauges(est);
  for (const char* k :
       {"stance_foot", "gyro_bias_state", "gyro_bias_nradps", "fused_bias_nradps", "fused_bias_sd_nradps"}) {
    EXPECT_EQ(g.count(k), 1u) << k;
  }
  EXPECT_EQ(g.at("stance_foot"), 0);      // no frame yet
  EXPECT_EQ(g.at("gyro_bias_state"), 0);  // estimating
  // Not counters: the golden fingerprint and the reports do not see them.
  for (const auto& [k, v] : est.methodCounters()) EXPECT_EQ(g.count(k), 0u) << k;
}

TEST(EstimatorGauges, TheGyroBiasIsEstimatingThenKnownAtTheStandstillAndMissedIfTheCartMovesAtOnce) {
  const sim::Scenario sc(sim::namedScenario("straight_20m"), 1001, kStart);
  const EstimatorConfig cfg;
  Estimator est{cfg};
  const double still_s = sc.config().motion.still_start_s;
  ASSERT_GT(still_s, 2 * cfg.gyro_bias.min_still_s);
  bool saw_estimating = false, saw_known_while_still = false;
  for (const EstimatorInput& in : test::simInputs(sc)) {
    est.push(in);
    const double t = 1e-6 * static_cast<double>(std::visit([](const auto& x) { return x.time_us; }, in) - kStart);
    const auto g = gauges(est);
    // The estimator holds inputs for ordering (its window), so judge only well inside each phase.
    if (t > 0.1 && t < 0.5 * cfg.gyro_bias.min_still_s) saw_estimating |= g.at("gyro_bias_state") == 0;
    if (t > cfg.gyro_bias.min_still_s + 0.5 && t < still_s - 0.5) saw_known_while_still |= g.at("gyro_bias_state") == 1;
  }
  est.flush();
  EXPECT_TRUE(saw_estimating);
  EXPECT_TRUE(saw_known_while_still);
  const auto g = gauges(est);
  EXPECT_EQ(g.at("gyro_bias_state"), 1);
  // The simulated turn-on bias is 0.5 mrad/s +- 0.2 (s.d., per session): the estimate is within 4 s.d. of it.
  const double bias_radps = 1e-9 * static_cast<double>(g.at("gyro_bias_nradps"));
  EXPECT_NEAR(bias_radps, sc.config().gyro.bias_radps, 4 * sc.config().gyro.bias_sd_radps);
  // The fused filter's bias agrees with the standstill estimate within 3 of its s.d., which is below the turn-on s.d.
  const double fused_sd = 1e-9 * static_cast<double>(g.at("fused_bias_sd_nradps"));
  std::printf("gyro bias %.3g rad/s (simulated turn-on %.3g +- %.3g), fused %.3g +- %.3g rad/s\n", bias_radps,
              sc.config().gyro.bias_radps, sc.config().gyro.bias_sd_radps,
              1e-9 * static_cast<double>(g.at("fused_bias_nradps")), fused_sd);
  EXPECT_GT(fused_sd, 0.0);
  EXPECT_LT(fused_sd, cfg.gyro.turn_on_bias_sd_radps);
  EXPECT_NEAR(1e-9 * static_cast<double>(g.at("fused_bias_nradps")), bias_radps, 3 * fused_sd);

  sim::ScenarioConfig moving = sim::namedScenario("straight_20m");
  moving.motion.still_start_s = 0.0;  // walks off at once: no standstill, no bias
  Estimator est2{cfg};
  for (const EstimatorInput& in : test::simInputs(sim::Scenario(moving, 1001, kStart))) est2.push(in);
  est2.flush();
  EXPECT_EQ(gauges(est2).at("gyro_bias_state"), 2);
}

TEST(EstimatorGauges, TheStanceFootFollowsTheSimulatedStance) {
  const sim::Scenario sc(sim::namedScenario("straight_20m"), 1001, kStart);
  FootReferenced foot{FootConfig{}};
  std::map<int64_t, int8_t> truth;
  for (const auto& t : sc.truth()) truth[t.time_us] = t.stance;
  int single = 0, agree = 0, left = 0, right = 0;
  for (const MocapFrame& f : sc.mocap()) {
    const FootStep step = foot.update(f);
    EXPECT_EQ(foot.stance(), step.stance);
    const auto it = truth.find(f.time_us);
    if (it == truth.end() || (it->second != 1 && it->second != 2)) continue;  // none or both feet down
    ++single;
    agree += static_cast<int>(foot.stance()) == it->second;
    left += foot.stance() == Foot::kLeft;
    right += foot.stance() == Foot::kRight;
  }
  // Single support is most of a walk's frames; the stance foot is the truth's in at least 95 % of them (it switches
  // by height with a margin, so a few frames after each heel strike lag), and both feet take their turn.
  std::printf("stance foot = the simulation's in %d of %d single-support frames (left %d, right %d)\n", agree, single,
              left, right);
  ASSERT_GT(single, 500);
  EXPECT_GE(agree, 0.95 * single) << agree << " of " << single;
  EXPECT_GT(left, single / 4);
  EXPECT_GT(right, single / 4);
}
