// Speed of the estimator against the physical limit: how fast a log can be read at all.
// Run: build/bin/mocart_bench (not part of the test suite; numbers depend on the machine).
#include "mocart/core/estimator.hpp"
#include "mocart/core/sim/scenario.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/logio.hpp"
#include "mocart/sim_events.hpp"

#include <benchmark/benchmark.h>

#include <cstdio>

namespace {

const std::vector<mocart::SimEvent>& events() {
  static const auto ev = [] {
    mocart::sim::Scenario sc(mocart::sim::namedScenario("rectangle_cw"), 1, 1700000000000000);
    return mocart::simEvents(sc, mocart::kSimEncoders | mocart::kSimGyro | mocart::kSimMocap, 1.0);
  }();
  return ev;
}

const std::string& logPath() {
  static const std::string path = [] {
    std::string p = "/tmp/mocart_bench.lcmlog";
    mocart::LogWriter w(p);
    for (const auto& e : events()) w.write(e.utime, e.channel, e.bytes);
    return p;
  }();
  return path;
}

// The floor: reading every event of the log and nothing else.
void BM_LogReadOnly(benchmark::State& st) {
  int64_t n = 0;
  for (auto _ : st) {
    mocart::LogReader r(logPath());
    mocart::LogEvent ev;
    while (r.next(ev)) ++n;
  }
  st.SetItemsProcessed(n);
}
BENCHMARK(BM_LogReadOnly)->Unit(benchmark::kMillisecond);

// What mocart-offline does per event: read, decode, estimate, encode.
void BM_OfflinePipeline(benchmark::State& st) {
  int64_t n = 0;
  for (auto _ : st) {
    mocart::LogReader r(logPath());
    size_t bytes = 0;
    mocart::EstimatorNode node(mocart::EstimatorConfig{},
                               [&](const std::string&, const std::vector<uint8_t>& b, int64_t) { bytes += b.size(); });
    mocart::LogEvent ev;
    while (r.next(ev)) {
      node.handle(ev.channel, ev.data.data(), ev.data.size());
      ++n;
    }
    node.flush();
    benchmark::DoNotOptimize(bytes);
  }
  st.SetItemsProcessed(n);
}
BENCHMARK(BM_OfflinePipeline)->Unit(benchmark::kMillisecond);

// The core alone: samples in, poses out (no bytes).
void BM_CoreEstimator(benchmark::State& st) {
  mocart::sim::Scenario sc(mocart::sim::namedScenario("rectangle_cw"), 1, 0);
  const auto enc = sc.encoders();
  const auto gyro = sc.gyro();
  const auto mocap = sc.mocap();
  int64_t n = 0;
  for (auto _ : st) {
    mocart::Estimator est(mocart::EstimatorConfig{});
    size_t i = 0, j = 0, k = 0;
    while (i < enc.size() || j < gyro.size() || k < mocap.size()) {
      if (j < gyro.size()) benchmark::DoNotOptimize(est.push(gyro[j++]));
      if (i < enc.size()) benchmark::DoNotOptimize(est.push(enc[i++]));
      if (k < mocap.size()) benchmark::DoNotOptimize(est.push(mocap[k++]));
    }
    benchmark::DoNotOptimize(est.flush());
    n += static_cast<int64_t>(enc.size() + gyro.size() + mocap.size());
  }
  st.SetItemsProcessed(n);
}
BENCHMARK(BM_CoreEstimator)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
