#include "protocol_stats.hpp"

#include "mocart/core/estimator.hpp"
#include "mocart/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace mocart::tools {

namespace {

struct Final {
  CartPose odom, gyro, foot, foot_raw;
};

Final run(const sim::ScenarioConfig& cfg, const EstimatorConfig& ec, uint64_t seed) {
  sim::Scenario sc(cfg, seed, 0);
  std::vector<std::pair<int64_t, EstimatorInput>> in;
  for (auto& e : sc.gyro()) in.emplace_back(e.time_us, e);
  for (auto& e : sc.encoders()) in.emplace_back(e.time_us, e);
  for (auto& e : sc.mocap()) in.emplace_back(e.time_us, e);
  std::stable_sort(in.begin(), in.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  Estimator est(ec);
  Final f;
  auto take = [&](const EstimatorOutputs& o) {
    for (const auto& p : o.poses) {
      (p.method == Method::kOdom   ? f.odom
       : p.method == Method::kGyro ? f.gyro
       : p.method == Method::kFoot ? f.foot
                                   : f.foot_raw) = p;
    }
  };
  for (auto& x : in) take(est.push(std::move(x.second)));
  take(est.flush());
  return f;
}

}  // namespace

ProtocolStats protocolStats(const SessionConfig& session, const ProtocolStatsOptions& o) {
  std::vector<double> raw, kf, odom_d, ro, rg, ho, hg;
  const auto sc = scenarioFor("straight_20m", session);
  for (int i = 0; i < o.straight; ++i) {
    const Final f = run(sc, session.estimator, o.straight_seed + static_cast<uint64_t>(i));
    raw.push_back(std::abs(forwardErrorPct(f.foot_raw.distance_m, 20.0)));
    kf.push_back(std::abs(forwardErrorPct(f.foot.distance_m, 20.0)));
    odom_d.push_back(forwardErrorPct(f.odom.distance_m, 20.0));
  }
  for (const char* name : {"rectangle_cw", "rectangle_ccw"}) {
    const auto cfg = scenarioFor(name, session);
    const double length = sim::Scenario(cfg, 0, 0).path().length();
    for (int i = 0; i < o.loops; ++i) {
      const uint64_t seed =
          o.loop_seed + static_cast<uint64_t>(i) + (std::string(name) == "rectangle_ccw" ? 100000 : 0);
      const Final f = run(cfg, session.estimator, seed);
      // Closed path: the true end is the start, heading a whole turn.
      ro.push_back(returnPositionErrorPct({f.odom.x_m, f.odom.y_m}, {0, 0}, length));
      rg.push_back(returnPositionErrorPct({f.gyro.x_m, f.gyro.y_m}, {0, 0}, length));
      ho.push_back(absHeadingErrorDeg(f.odom.yaw_rad, 0.0));
      hg.push_back(absHeadingErrorDeg(f.gyro.yaw_rad, 0.0));
    }
  }
  return {
      {"foot raw |forward error| % (paper 3.8)", raw},       {"foot Kalman |forward error| % (paper 2.7)", kf},
      {"odometry signed straight distance error %", odom_d}, {"odometry return error % (paper 1.7, s.d. 0.62)", ro},
      {"gyro return error % (paper 0.3, s.d. 0.16)", rg},    {"odometry heading error deg (paper 10, s.d. 4.07)", ho},
      {"gyro heading error deg (paper 1.7, s.d. 1.19)", hg}};
}

std::string formatProtocolStats(const ProtocolStats& stats) {
  std::string out;
  for (const auto& [name, v] : stats) {
    const Stats s = mocart::stats(v);
    char line[160];
    std::snprintf(line, sizeof line, "%-50s n=%4d  mean %7.3f  s.d. %6.3f\n", name.c_str(), s.n, s.mean, s.sd);
    out += line;
  }
  return out;
}

}  // namespace mocart::tools
