#include "mocart/drivers/source.hpp"

#include "mocart/process.hpp"

#include <cmath>

namespace mocart::drivers {

SimSource::SimSource(std::vector<SimEvent> events, int64_t start_utime, double speed, std::string what)
    : events_(std::move(events)), start_utime_(start_utime), speed_(speed), what_(std::move(what)) {}

bool SimSource::next(Outgoing& out) {
  if (i_ >= events_.size()) return false;
  const SimEvent& ev = events_[i_];
  const int64_t due = start_utime_ + static_cast<int64_t>(std::llround(static_cast<double>(ev.utime - start_utime_) / speed_));
  if (!sleepUntil(due)) return false;
  out = std::move(events_[i_++]);
  return true;
}

}  // namespace mocart::drivers
