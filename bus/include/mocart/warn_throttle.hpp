// Rate-limited warnings for a process's log: the first few of a kind in full, then one summary line a period with
// the count of those not shown, so that a flood of junk on the bus cannot flood the disk with log lines (every
// message is still counted where it is counted: the STATUS counters). Pure: the caller gives the time.
#pragma once

#include <cstdint>

namespace mocart {

class WarnThrottle {
 public:
  /// `burst` lines in full, then summaries at most every `period_us`; after `quiet_us` without an occurrence the
  /// next ones are shown in full again.
  explicit WarnThrottle(int burst = 5, int64_t period_us = 1'000'000, int64_t quiet_us = 10'000'000)
      : burst_(burst), period_us_(period_us), quiet_us_(quiet_us) {}

  /// One occurrence at now_us: true if it is to be logged in full; otherwise it is counted for the next summary.
  bool allow(int64_t now_us) {
    if (suppressed_ == 0 && seen_ && now_us - last_us_ >= quiet_us_) shown_ = 0;
    seen_ = true;
    last_us_ = now_us;
    if (shown_ < burst_) {
      ++shown_;
      return true;
    }
    if (suppressed_ == 0 && summary_us_ < 0) summary_us_ = now_us;  // the first summary a period after the burst
    ++suppressed_;
    return false;
  }

  /// The count not shown since the last summary, if a summary is due at now_us (the count is then taken), else 0.
  /// Call it from the process's loop as well, so the last summary comes out when the occurrences stop.
  int64_t takeSummary(int64_t now_us) {
    if (suppressed_ == 0 || now_us - summary_us_ < period_us_) return 0;
    const int64_t n = suppressed_;
    suppressed_ = 0;
    summary_us_ = now_us;
    return n;
  }

 private:
  int burst_;
  int64_t period_us_, quiet_us_;
  int shown_ = 0;
  bool seen_ = false;
  int64_t last_us_ = 0;
  int64_t summary_us_ = -1;
  int64_t suppressed_ = 0;
};

}  // namespace mocart
