#include "mocart/drivers/source.hpp"

#include "mocart/process.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

namespace mocart::drivers {

SimSource::SimSource(NextEvent next_event, int64_t start_utime, double speed, std::string what, bool join_late)
    : next_event_(std::move(next_event)),
      start_utime_(start_utime),
      speed_(speed),
      what_(std::move(what)),
      join_late_(join_late) {}

SimSource::SimSource(std::vector<SimEvent> events, int64_t start_utime, double speed, std::string what, bool join_late)
    : SimSource(
          [events = std::make_shared<std::vector<SimEvent>>(std::move(events)), i = size_t{0}](SimEvent& ev) mutable {
            if (i >= events->size()) return false;
            ev = std::move((*events)[i++]);
            return true;
          },
          start_utime, speed, std::move(what), join_late) {}

int64_t SimSource::dueUs(const SimEvent& ev) const {
  return base_ + static_cast<int64_t>(std::llround(static_cast<double>(ev.utime - start_utime_) / speed_));
}

bool SimSource::next(Outgoing& out) {
  if (!started_) {
    // The start time is on the wall clock (the launcher gives the same to every driver); from then on the pace
    // follows the host clock, so a step of the wall clock mid-session neither stalls nor bursts the simulation.
    if (!sleepUntilWall(start_utime_)) return false;
    const int64_t late_us = std::max<int64_t>(0, wallUtime() - start_utime_);
    base_ = nowUtime() - late_us;
    started_ = true;
    have_pending_ = next_event_(pending_);
    // A rejoin skips what is due by the time it gets there (making the skipped messages takes time too).
    while (join_late_ && have_pending_ && dueUs(pending_) < nowUtime()) {
      ++skipped_;
      have_pending_ = next_event_(pending_);
    }
  }
  if (!have_pending_) return false;
  if (!sleepUntil(dueUs(pending_))) return false;
  out = std::move(pending_);
  have_pending_ = next_event_(pending_);
  return true;
}

}  // namespace mocart::drivers
