// Speed of the estimator against the physical limit: how fast a log can be read at all.
// Run: build/bin/mocart_bench (not part of the test suite; numbers depend on the machine).
#include "mocart/convert.hpp"
#include "mocart/core/estimator.hpp"
#include "mocart/core/smoothed_markers.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/logio.hpp"
#include "mocart/sim/scenario.hpp"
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

// The I/O floor of mocart-offline: every event read and written unchanged (mocart-bench-logcopy; bench/offline.sh).
void BM_LogCopy(benchmark::State& st) {
  int64_t n = 0;
  for (auto _ : st) {
    mocart::LogReader r(logPath());
    mocart::LogWriter w("/tmp/mocart_bench_copy.lcmlog");
    mocart::LogEvent ev;
    while (r.next(ev)) {
      w.write(ev.timestamp_us, ev.channel, ev.data);
      ++n;
    }
    w.close();
  }
  st.SetItemsProcessed(n);
  std::remove("/tmp/mocart_bench_copy.lcmlog");
}
BENCHMARK(BM_LogCopy)->Unit(benchmark::kMillisecond);

// What mocart-offline --no-smooth does per event: read, copy to the output, decode, estimate, encode, write. Items are
// the events read, as in BM_LogCopy (compare the two: what the estimation adds to the I/O).
void BM_OfflinePipeline(benchmark::State& st) {
  int64_t n = 0;
  for (auto _ : st) {
    mocart::LogReader r(logPath());
    mocart::LogWriter w("/tmp/mocart_bench_offline.lcmlog");
    int64_t ts = 0;
    mocart::EstimatorNode node(mocart::EstimatorConfig{}, [&](const std::string& ch, const std::vector<uint8_t>& b,
                                                              int64_t) { w.write(ts, ch, b); });
    mocart::LogEvent ev;
    while (r.next(ev)) {
      ts = ev.timestamp_us;
      w.write(ev.timestamp_us, ev.channel, ev.data);
      node.handle(ev.channel, ev.data.data(), ev.data.size());
      ++n;
    }
    node.flush();
    w.close();
  }
  st.SetItemsProcessed(n);
  std::remove("/tmp/mocart_bench_offline.lcmlog");
}
BENCHMARK(BM_OfflinePipeline)->Unit(benchmark::kMillisecond);

// One MOCAP message of the simulation (its marker count) checked and decoded, as the estimator's input and into a kept
// frame (mocart-offline's second pass).
const std::vector<uint8_t>& mocapBytes() {
  static const std::vector<uint8_t> b = [] {
    for (const auto& e : events()) {
      if (e.channel == mocart::input(mocart::Stream::kMocap).channel) return e.bytes;
    }
    return std::vector<uint8_t>{};
  }();
  return b;
}
void BM_DecodeMocapInput(benchmark::State& st) {
  const auto& b = mocapBytes();
  for (auto _ : st) benchmark::DoNotOptimize(mocart::decodeInput(mocart::Stream::kMocap, b.data(), b.size()));
  st.SetItemsProcessed(st.iterations());
  st.SetLabel(std::to_string(b.size()) + " B");
}
BENCHMARK(BM_DecodeMocapInput);
void BM_DecodeMocapInto(benchmark::State& st) {
  const auto& b = mocapBytes();
  mocart::MocapFrame f;
  for (auto _ : st) benchmark::DoNotOptimize(mocart::decodeMocapInto(b.data(), b.size(), f));
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_DecodeMocapInto);

// One frame's MARKERS_WORLD message encoded into a kept buffer (EstimatorNode's emit).
void BM_EncodeMarkersWorld(benchmark::State& st) {
  const auto& b = mocapBytes();
  mocart::MocapFrame f;
  mocart::decodeMocapInto(b.data(), b.size(), f);
  mocart::CartPose p;
  const mocart::WorldMarkers wm = mocart::placeMarkers(f, p, 10.0);
  std::vector<uint8_t> out;
  int64_t seq = 0;
  for (auto _ : st) {
    mocart::encodeMarkersWorld(wm, seq++, out);
    benchmark::DoNotOptimize(out.data());
  }
  st.SetItemsProcessed(st.iterations());
}
BENCHMARK(BM_EncodeMarkersWorld);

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
