// A simulated session's sensor samples as the estimator's inputs, in time order (for tests of core's Estimator).
#pragma once

#include "mocart/core/registry.hpp"
#include "mocart/sim/scenario.hpp"

#include <algorithm>
#include <utility>
#include <vector>

namespace mocart::test {

inline std::vector<EstimatorInput> simInputs(const sim::Scenario& sc) {
  std::vector<std::pair<int64_t, EstimatorInput>> v;
  for (auto& e : sc.encoders()) v.push_back({e.time_us, e});
  for (auto& e : sc.gyro()) v.push_back({e.time_us, e});
  for (auto& e : sc.mocap()) v.push_back({e.time_us, e});
  std::stable_sort(v.begin(), v.end(), [](auto& a, auto& b) { return a.first < b.first; });
  std::vector<EstimatorInput> out;
  for (auto& x : v) out.push_back(std::move(x.second));
  return out;
}

}  // namespace mocart::test
