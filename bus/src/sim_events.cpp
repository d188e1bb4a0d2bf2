#include "mocart/sim_events.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"

#include <algorithm>

namespace mocart {

SimEventStream::SimEventStream(const sim::Scenario& sc, unsigned sensors, double speed_factor)
    : sc_(sc),
      sensors_(sensors),
      info_last_(static_cast<int64_t>(sc.duration_s())),
      truth_(sc),
      gyro_(sc),
      enc_(sc),
      mocap_(sc),
      last_us_(sc.start_us()) {
  if (sensors & kSimTruth) {
    info_.scenario = sc.config().name;
    info_.seed = static_cast<int64_t>(sc.seed());
    info_.path_kind = sc.config().path_kind;
    info_.direction = sc.path().closed() ? (sc.config().clockwise ? 1 : -1) : 0;
    info_.path_length_m = sc.path().length() * std::max(1, sc.config().laps);  // every lap driven
    info_.closed = sc.path().closed();
    info_.speed_factor = speed_factor;
    info_.start_utime = sc.start_us();
  }
  for (int r = 0; r < kRanks; ++r) pull(r);
}

void SimEventStream::pull(int rank) {
  switch (rank) {
    case 0:
      have_[0] = (sensors_ & kSimTruth) && info_s_ <= info_last_;
      if (have_[0]) due_[0] = sc_.start_us() + info_s_ * 1000000;
      break;
    case 1:
      have_[1] = (sensors_ & kSimTruth) && truth_.next(truth_s_);
      if (have_[1]) due_[1] = truth_s_.time_us;
      break;
    case 2:
      have_[2] = (sensors_ & kSimGyro) && gyro_.next(gyro_s_);
      if (have_[2]) due_[2] = gyro_s_.time_us;
      break;
    case 3:
      have_[3] = (sensors_ & kSimEncoders) && enc_.next(enc_s_);
      if (have_[3]) due_[3] = enc_s_.time_us;
      break;
    default:
      have_[4] = (sensors_ & kSimMocap) && mocap_.next(mocap_f_);
      if (have_[4]) due_[4] = mocap_f_.time_us;
      break;
  }
}

bool SimEventStream::next(SimEvent& ev) {
  if (have_points_) {
    have_points_ = false;
    std::swap(ev, points_);
    return true;
  }
  // Each stream is in time order, so always giving the earliest (then lowest-ranked) pending message is the stable
  // sort by (time, rank) of all of them.
  int best = -1;
  for (int r = 0; r < kRanks; ++r)
    if (have_[r] && (best < 0 || due_[r] < due_[best])) best = r;
  if (best < 0) return false;
  ev.utime = last_us_ = due_[best];
  switch (best) {
    case 0:
      info_.utime = due_[0];
      ev.channel = channels::kSessionInfo;
      ev.bytes = encode(info_);
      ++info_s_;
      break;
    case 1:
      ev.channel = channels::kGroundTruth;
      ev.bytes = encode(toLcm(truth_s_));
      break;
    case 2:
      ev.channel = channels::kGyro;
      ev.bytes = encode(toLcm(gyro_s_));
      break;
    case 3:
      ev.channel = channels::kEncoders;
      ev.bytes = encode(toLcm(enc_s_));
      break;
    default: {
      int n = 0;
      mocap_out_.writeMocap(mocap_f_, mocap_f_.time_us, mocap_f_.time_us,
                            [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t t) {
                              SimEvent& e = n++ == 0 ? ev : points_;
                              e.utime = t;
                              e.channel = ch;
                              e.bytes = b;
                            });
      have_points_ = n == 2;
      break;
    }
  }
  pull(best);
  return true;
}

double SimEventStream::fraction() const {
  const double total_us = std::max(1.0, sc_.duration_s() * 1e6);
  return std::clamp(static_cast<double>(last_us_ - sc_.start_us()) / total_us, 0.0, 1.0);
}

void forEachSimEvent(const sim::Scenario& sc, unsigned sensors, double speed_factor,
                     const std::function<void(const SimEvent& event)>& sink,
                     const std::function<void(double fraction)>& on_progress) {
  SimEventStream stream(sc, sensors, speed_factor);
  SimEvent ev;
  int64_t sent = 0;
  while (stream.next(ev)) {
    sink(ev);
    if (on_progress && ++sent % 512 == 0) on_progress(stream.fraction());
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
