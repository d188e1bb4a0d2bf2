#include "mocart/drivers/source.hpp"

#include "mocart/process.hpp"

#include <algorithm>
#include <cmath>

namespace mocart::drivers {

SimSource::SimSource(std::vector<SimEvent> events, int64_t start_utime, double speed, std::string what, bool join_late)
    : events_(std::move(events)),
      start_utime_(start_utime),
      speed_(speed),
      what_(std::move(what)),
      join_late_(join_late) {}

bool SimSource::next(Outgoing& out) {
  if (i_ >= events_.size()) return false;
  if (!started_) {
    // The start time is on the wall clock (the launcher gives the same to every driver); from then on the pace
    // follows the host clock, so a step of the wall clock mid-session neither stalls nor bursts the simulation.
    if (!sleepUntilWall(start_utime_)) return false;
    const int64_t late_us = std::max<int64_t>(0, wallUtime() - start_utime_);
    base_ = nowUtime() - late_us;
    started_ = true;
    if (join_late_) {
      const double now_sim_us = static_cast<double>(late_us) * speed_;
      while (i_ < events_.size() && static_cast<double>(events_[i_].utime - start_utime_) < now_sim_us)
        ++i_, ++skipped_;
      if (i_ >= events_.size()) return false;
    }
  }
  const SimEvent& ev = events_[i_];
  const int64_t due = base_ + static_cast<int64_t>(std::llround(static_cast<double>(ev.utime - start_utime_) / speed_));
  if (!sleepUntil(due)) return false;
  out = std::move(events_[i_++]);
  return true;
}

}  // namespace mocart::drivers
