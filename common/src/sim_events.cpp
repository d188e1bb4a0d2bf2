#include "mocart/sim_events.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"

#include <mocart/session_info_t.hpp>

#include <algorithm>

namespace mocart {

void forEachSimEvent(const sim::Scenario& sc, unsigned sensors, double speed_factor,
                     const std::function<void(const SimEvent& event)>& sink,
                     const std::function<void(double fraction)>& on_progress) {
  // One source per stream, ranked as at equal instants: SESSION_INFO, GROUND_TRUTH, GYRO, ENCODERS, MOCAP. Each
  // stream is in time order, so always sending the earliest (then lowest-ranked) pending message is the stable sort
  // by (time, rank) of all of them.
  session_info_t info;
  int64_t info_s = 0;
  const int64_t info_last = static_cast<int64_t>(sc.duration_s());
  if (sensors & kSimTruth) {
    info.scenario = sc.config().name;
    info.seed = static_cast<int64_t>(sc.seed());
    info.path_kind = sc.config().path_kind;
    info.direction = sc.path().closed() ? (sc.config().clockwise ? 1 : -1) : 0;
    info.path_length_m = sc.path().length() * std::max(1, sc.config().laps);  // every lap driven
    info.closed = sc.path().closed();
    info.speed_factor = speed_factor;
    info.start_utime = sc.start_us();
  }
  sim::Scenario::TruthStream truth(sc);
  sim::Scenario::GyroStream gyro(sc);
  sim::Scenario::EncoderStream enc(sc);
  sim::Scenario::MocapStream mocap(sc);
  sim::TruthSample truth_s;
  GyroSample gyro_s;
  EncoderSample enc_s;
  MocapFrame mocap_f;
  constexpr int kRanks = 5;
  bool have[kRanks] = {false, false, false, false, false};
  int64_t due[kRanks] = {0, 0, 0, 0, 0};
  auto pull = [&](int rank) {
    switch (rank) {
      case 0:
        have[0] = (sensors & kSimTruth) && info_s <= info_last;
        if (have[0]) due[0] = sc.start_us() + info_s * 1000000;
        break;
      case 1:
        have[1] = (sensors & kSimTruth) && truth.next(truth_s);
        if (have[1]) due[1] = truth_s.time_us;
        break;
      case 2:
        have[2] = (sensors & kSimGyro) && gyro.next(gyro_s);
        if (have[2]) due[2] = gyro_s.time_us;
        break;
      case 3:
        have[3] = (sensors & kSimEncoders) && enc.next(enc_s);
        if (have[3]) due[3] = enc_s.time_us;
        break;
      default:
        have[4] = (sensors & kSimMocap) && mocap.next(mocap_f);
        if (have[4]) due[4] = mocap_f.time_us;
        break;
    }
  };
  for (int r = 0; r < kRanks; ++r) pull(r);
  SimEvent ev;
  const double total_us = std::max(1.0, sc.duration_s() * 1e6);
  int64_t sent = 0;
  for (;;) {
    int best = -1;
    for (int r = 0; r < kRanks; ++r)
      if (have[r] && (best < 0 || due[r] < due[best])) best = r;
    if (best < 0) break;
    ev.utime = due[best];
    switch (best) {
      case 0:
        info.utime = due[0];
        ev.channel = channels::kSessionInfo;
        ev.bytes = encode(info);
        ++info_s;
        break;
      case 1:
        ev.channel = channels::kGroundTruth;
        ev.bytes = encode(toLcm(truth_s));
        break;
      case 2:
        ev.channel = channels::kGyro;
        ev.bytes = encode(toLcm(gyro_s));
        break;
      case 3:
        ev.channel = channels::kEncoders;
        ev.bytes = encode(toLcm(enc_s));
        break;
      default:
        ev.channel = channels::kMocap;
        ev.bytes = encode(toLcm(mocap_f));
        break;
    }
    sink(ev);
    pull(best);
    if (on_progress && ++sent % 512 == 0)
      on_progress(std::clamp(static_cast<double>(ev.utime - sc.start_us()) / total_us, 0.0, 1.0));
  }
  if (on_progress) on_progress(1.0);
}

std::vector<SimEvent> simEvents(const sim::Scenario& sc, unsigned sensors, double speed_factor,
                                const std::function<void(double fraction)>& on_progress) {
  std::vector<SimEvent> out;
  forEachSimEvent(
      sc, sensors, speed_factor, [&](const SimEvent& e) { out.push_back(e); }, on_progress);
  return out;
}

}  // namespace mocart
