#include "mocart/sim_events.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"

#include <mocart/session_info_t.hpp>

#include <algorithm>

namespace mocart {

std::vector<SimEvent> simEvents(const sim::Scenario& sc, unsigned sensors, double speed_factor,
                                const std::function<void(double fraction)>& on_progress) {
  struct Tagged {
    SimEvent ev;
    int rank;
  };
  std::vector<Tagged> all;
  // Progress: each stage's share of the work (measured on straight_1000m: the mocap frames, with every marker
  // placed, and the time ordering take most of it).
  constexpr double kTruth = 1, kGyro = 1, kEncoders = 1, kMocap = 4, kSort = 2;
  const double total = ((sensors & kSimTruth) ? kTruth : 0) + ((sensors & kSimGyro) ? kGyro : 0) +
                       ((sensors & kSimEncoders) ? kEncoders : 0) + ((sensors & kSimMocap) ? kMocap : 0) + kSort;
  double before = 0;  // work done before the current stage
  auto at = [&](double stage, size_t i, size_t n) {
    if (on_progress && (i % 1024 == 0 || i + 1 == n))
      on_progress((before + stage * static_cast<double>(i + 1) / static_cast<double>(std::max<size_t>(n, 1))) / total);
  };
  if (sensors & kSimTruth) {
    session_info_t info;
    info.scenario = sc.config().name;
    info.seed = static_cast<int64_t>(sc.seed());
    info.path_kind = sc.config().path_kind;
    info.direction = sc.path().closed() ? (sc.config().clockwise ? 1 : -1) : 0;
    info.path_length_m = sc.path().length();
    info.closed = sc.path().closed();
    info.speed_factor = speed_factor;
    info.start_utime = sc.start_us();
    for (int64_t s = 0; s <= static_cast<int64_t>(sc.duration_s()); ++s) {
      info.utime = sc.start_us() + s * 1000000;
      all.push_back({{info.utime, channels::kSessionInfo, encode(info)}, 0});
    }
    const auto truth = sc.truth();
    for (size_t i = 0; i < truth.size(); ++i) {
      all.push_back({{truth[i].time_us, channels::kGroundTruth, encode(toLcm(truth[i]))}, 1});
      at(kTruth, i, truth.size());
    }
    before += kTruth;
  }
  if (sensors & kSimGyro) {
    const auto gyro = sc.gyro();
    for (size_t i = 0; i < gyro.size(); ++i) {
      all.push_back({{gyro[i].time_us, channels::kGyro, encode(toLcm(gyro[i]))}, 2});
      at(kGyro, i, gyro.size());
    }
    before += kGyro;
  }
  if (sensors & kSimEncoders) {
    const auto enc = sc.encoders();
    for (size_t i = 0; i < enc.size(); ++i) {
      all.push_back({{enc[i].time_us, channels::kEncoders, encode(toLcm(enc[i]))}, 3});
      at(kEncoders, i, enc.size());
    }
    before += kEncoders;
  }
  if (sensors & kSimMocap) {
    const auto mocap = sc.mocap();
    for (size_t i = 0; i < mocap.size(); ++i) {
      all.push_back({{mocap[i].time_us, channels::kMocap, encode(toLcm(mocap[i]))}, 4});
      at(kMocap, i, mocap.size());
    }
    before += kMocap;
  }
  std::stable_sort(all.begin(), all.end(), [](const Tagged& a, const Tagged& b) {
    return a.ev.utime != b.ev.utime ? a.ev.utime < b.ev.utime : a.rank < b.rank;
  });
  if (on_progress) on_progress(1.0);
  std::vector<SimEvent> out;
  out.reserve(all.size());
  for (auto& t : all) out.push_back(std::move(t.ev));
  return out;
}

}  // namespace mocart
