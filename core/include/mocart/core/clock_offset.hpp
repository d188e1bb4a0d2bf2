// Clock agreement by ping/echo (NTP's on-wire exchange) with the minimum-latency rule. Pure: times are passed in.
//
// A requester sends at t1 (its clock), the reference receives at t2 and answers at t3 (the reference's clock), the
// requester receives the answer at t4 (its clock). With theta the reference's clock minus the requester's:
//   theta = ((t2 - t1) + (t3 - t4)) / 2,   rtt = (t4 - t1) - (t3 - t2).
// theta is exact when the two one-way delays are equal; otherwise it is off by half their difference, which is at
// most rtt / 2. So among the recent samples the one with the smallest rtt is the one to believe: the estimate is
// the theta of the minimum-rtt sample over a sliding window of the last `window` samples (a queueing delay in one
// direction makes a sample's rtt large and its theta wrong; it is simply not chosen).
//
// mocart reports the offset of the requester's host: offset = requester - reference = -theta (positive: this host's
// clock is ahead of the reference; a stamp on this host in reference time is stamp - offset).
#pragma once

#include "mocart/core/safe_math.hpp"

#include <cstddef>
#include <cstdint>
#include <deque>

namespace mocart {

struct ClockExchange {
  int64_t t1 = 0, t2 = 0, t3 = 0, t4 = 0;
  /// Reference minus requester.
  int64_t theta() const { return satAdd(satSub(t2, t1), satSub(t3, t4)) / 2; }
  int64_t rtt() const { return satSub(satSub(t4, t1), satSub(t3, t2)); }
};

class MinRttClockOffset {
 public:
  explicit MinRttClockOffset(size_t window = 16) : window_(window == 0 ? 1 : window) {}

  /// One exchange. Rejected (false, not counted) when it cannot be real: the answer received before the request
  /// was sent (t4 < t1), the reference answering before it received (t3 < t2), or a negative rtt.
  bool add(const ClockExchange& e) {
    if (e.t4 < e.t1 || e.t3 < e.t2 || e.rtt() < 0) {
      ++rejected_;
      return false;
    }
    samples_.push_back(e);
    if (samples_.size() > window_) samples_.pop_front();
    ++count_;
    return true;
  }
  bool valid() const { return !samples_.empty(); }
  /// The best sample of the window: the smallest rtt (the latest of equals). Only when valid().
  const ClockExchange& best() const {
    size_t b = 0;
    for (size_t i = 1; i < samples_.size(); ++i) {
      if (samples_[i].rtt() <= samples_[b].rtt()) b = i;
    }
    return samples_[b];
  }
  /// This host's clock minus the reference's, us (0 until valid()).
  int64_t offsetUs() const { return valid() ? -best().theta() : 0; }
  /// The rtt of the sample the offset comes from, us (0 until valid()).
  int64_t rttUs() const { return valid() ? best().rtt() : 0; }
  /// Exchanges accepted since construction.
  int64_t samples() const { return count_; }
  int64_t rejected() const { return rejected_; }

 private:
  size_t window_;
  std::deque<ClockExchange> samples_;
  int64_t count_ = 0, rejected_ = 0;
};

}  // namespace mocart
