// mocart-protocol-stats: the paper's protocol over many simulated sessions, in-process (core only, no bus, no logs),
// to see where the simulation's error models put the paper's methods (docs/simulation.md). The main job runs the
// protocol through logs and mocart-offline instead; both use the same core.
#include "mocart/config.hpp"
#include "mocart/core/estimator.hpp"
#include "mocart/core/metrics.hpp"
#include "mocart/core/sim/scenario.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>

namespace {

struct Final {
  mocart::CartPose odom, gyro, foot, foot_raw;
};

Final run(const mocart::sim::ScenarioConfig& cfg, const mocart::EstimatorConfig& ec, uint64_t seed) {
  mocart::sim::Scenario sc(cfg, seed, 0);
  std::vector<std::pair<int64_t, mocart::EstimatorInput>> in;
  for (auto& e : sc.gyro()) in.emplace_back(e.time_us, e);
  for (auto& e : sc.encoders()) in.emplace_back(e.time_us, e);
  for (auto& e : sc.mocap()) in.emplace_back(e.time_us, e);
  std::stable_sort(in.begin(), in.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  mocart::Estimator est(ec);
  Final f;
  auto take = [&](const mocart::EstimatorOutputs& o) {
    for (const auto& p : o.poses) {
      (p.method == mocart::Method::kOdom   ? f.odom
       : p.method == mocart::Method::kGyro ? f.gyro
       : p.method == mocart::Method::kFoot ? f.foot
                                           : f.foot_raw) = p;
    }
  };
  for (auto& x : in) take(est.push(std::move(x.second)));
  take(est.flush());
  return f;
}

void print(const char* name, const std::vector<double>& v) {
  const mocart::Stats s = mocart::stats(v);
  std::printf("%-50s n=%4d  mean %7.3f  s.d. %6.3f\n", name, s.n, s.mean, s.sd);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocart-protocol-stats: the paper's protocol over many simulated sessions, in-process"};
  int straight = 100, loops = 50;
  uint64_t straight_seed = 5000, loop_seed = 7000;
  std::string config_path;
  app.add_option("--straight", straight, "straight 20 m walks");
  app.add_option("--loops", loops, "rectangles per direction (CW and CCW)");
  app.add_option("--straight-seed", straight_seed, "first seed of the straight walks");
  app.add_option("--loop-seed", loop_seed, "first seed of the loops (CCW use seed + 100000)");
  app.add_option("--config", config_path, "session config (error models, estimator)")->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-protocol-stats");
  return mocart::guardedMain([&] {
    const auto session = mocart::loadSessionConfig(config_path);
    std::vector<double> raw, kf, odom_d, ro, rg, ho, hg;
    const auto sc = mocart::scenarioFor("straight_20m", session);
    for (int i = 0; i < straight; ++i) {
      const Final f = run(sc, session.estimator, straight_seed + static_cast<uint64_t>(i));
      raw.push_back(std::abs(mocart::forwardErrorPct(f.foot_raw.distance_m, 20.0)));
      kf.push_back(std::abs(mocart::forwardErrorPct(f.foot.distance_m, 20.0)));
      odom_d.push_back(mocart::forwardErrorPct(f.odom.distance_m, 20.0));
    }
    for (const char* name : {"rectangle_cw", "rectangle_ccw"}) {
      const auto cfg = mocart::scenarioFor(name, session);
      const double length = mocart::sim::Scenario(cfg, 0, 0).path().length();
      for (int i = 0; i < loops; ++i) {
        const uint64_t seed =
            loop_seed + static_cast<uint64_t>(i) + (std::string(name) == "rectangle_ccw" ? 100000 : 0);
        const Final f = run(cfg, session.estimator, seed);
        // Closed path: the true end is the start, heading a whole turn.
        ro.push_back(mocart::returnPositionErrorPct({f.odom.x_m, f.odom.y_m}, {0, 0}, length));
        rg.push_back(mocart::returnPositionErrorPct({f.gyro.x_m, f.gyro.y_m}, {0, 0}, length));
        ho.push_back(mocart::absHeadingErrorDeg(f.odom.yaw_rad, 0.0));
        hg.push_back(mocart::absHeadingErrorDeg(f.gyro.yaw_rad, 0.0));
      }
    }
    print("foot raw |forward error| % (paper 3.8)", raw);
    print("foot Kalman |forward error| % (paper 2.7)", kf);
    print("odometry signed straight distance error %", odom_d);
    print("odometry return error % (paper 1.7, s.d. 0.62)", ro);
    print("gyro return error % (paper 0.3, s.d. 0.16)", rg);
    print("odometry heading error deg (paper 10, s.d. 4.07)", ho);
    print("gyro heading error deg (paper 1.7, s.d. 1.19)", hg);
    return 0;
  });
}
