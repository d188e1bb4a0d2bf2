// Device clocks mapped to host time. Pure: times are passed in. No input, however wild, causes signed overflow:
// every sum and difference of int64 times is saturating.
#pragma once

#include "mocart/core/safe_math.hpp"

#include <cstdint>
#include <limits>
#include <vector>

namespace mocart {

/// Unwraps a wrapping unsigned counter (32-bit counts, 32-bit microsecond clocks) into 64 bits:
/// each step is the signed difference (int32_t)(new - old), accumulated.
class Unwrap32 {
 public:
  int64_t update(uint32_t v) {
    if (!have_) {
      have_ = true;
      acc_ = v;
    } else {
      acc_ = satAdd(acc_, static_cast<int32_t>(v - last_));
    }
    last_ = v;
    return acc_;
  }
  bool started() const { return have_; }

 private:
  bool have_ = false;
  uint32_t last_ = 0;
  int64_t acc_ = 0;
};

/// What the clock map did with one observation.
enum class ClockObservation {
  kFirst,     ///< the first observation (after construction or reset()): it set the offset
  kAccepted,  ///< consistent with the map: used for the offset
  kRejected,  ///< a wild device time (see PassiveClockMap): not used; stamp the sample with its receive time
  kResynced,  ///< the last resync_after rejected observations agreed: the device clock really jumped; re-synced
};

struct ClockMapOptions {
  double max_drift = 1e-4;         ///< the largest relative rate between the clocks (1e-4 = 100 ppm)
  int64_t tolerance_us = 1000000;  ///< offset change allowed beyond max_drift x elapsed (latency included)
  /// A clock jump: at least resync_after consecutive rejected observations, covering resync_span_us of device
  /// time, whose implied offsets agree within resync_agree_us (more than the transport's latency jitter).
  int resync_after = 10;
  int64_t resync_span_us = 100000;
  int64_t resync_agree_us = 20000;
};

/// Passive minimum-latency clock mapping (Olson, IROS 2010): host = device + offset, where the offset follows the
/// lowest observed (host receive - device time) and may drift up at a bounded rate, so transport latency spikes
/// never pull timestamps late and a slowly drifting device clock is followed.
///
/// Hardening: an observation is rejected (counted, not used) when it is wild: its implied offset differs from the
/// map's by more than max_drift x |device elapsed| + tolerance_us (either way: a device time far ahead of the host
/// is impossible, one far behind is a latency beyond belief or a clock that jumped back), or its device time runs
/// backward. Consecutive rejected observations that agree with each other (see ClockMapOptions: 10 of them over
/// 0.1 s of device time, implied offsets within 20 ms, device time increasing) mean the device clock really
/// jumped: the map re-synchronises to them. reset() (a new connection, a device reset) starts the map again at the
/// next observation.
class PassiveClockMap {
 public:
  explicit PassiveClockMap(double max_drift = 1e-4) { o_.max_drift = max_drift; }
  explicit PassiveClockMap(const ClockMapOptions& o) : o_(o) {}

  /// One observation: the device instant and an upper bound of its host time (the receive time). Updates the
  /// offset unless rejected.
  ClockObservation observe(int64_t device_us, int64_t host_recv_us) {
    const int64_t candidate = satSub(host_recv_us, device_us);
    const bool overflow = candidate == kMax || candidate == kMin;
    if (!have_) {
      if (overflow) {  // no offset can be derived from this: wait for a sane observation
        ++rejected_;
        return ClockObservation::kRejected;
      }
      start(device_us, candidate);
      return ClockObservation::kFirst;
    }
    const int64_t elapsed = satAbsDiff(device_us, last_device_us_);
    const int64_t window = satAdd(satFromDouble(o_.max_drift * static_cast<double>(elapsed)), o_.tolerance_us);
    const bool backward = device_us < last_device_us_;
    if (!overflow && !backward && satAbsDiff(candidate, offset_) <= window) {
      // The offset may have risen by max_drift x the device time since the last minimum (the anchor): computed
      // from the anchor, so that a rise of a fraction of a microsecond per sample is not lost to rounding.
      const int64_t since = satSub(device_us, anchor_device_us_);
      const int64_t allowed = satAdd(anchor_offset_, satFromDouble(o_.max_drift * static_cast<double>(since)));
      if (candidate < allowed) {
        offset_ = candidate;
        anchor_offset_ = candidate;
        anchor_device_us_ = device_us;
      } else {
        offset_ = allowed;
      }
      last_device_us_ = device_us;
      pending_ = 0;
      return ClockObservation::kAccepted;
    }
    ++rejected_;
    if (overflow) {
      pending_ = 0;
      return ClockObservation::kRejected;
    }
    // Does it agree with the rejected run so far? (A stable new offset: implied offsets within resync_agree_us of
    // each other. A USB stall's flush does not: its implied offsets fall 1 ms per ms of device time.)
    const int64_t lo = candidate < pending_min_ ? candidate : pending_min_;
    const int64_t hi = candidate > pending_max_ ? candidate : pending_max_;
    if (pending_ > 0 && device_us > pending_last_device_ && satSub(hi, lo) <= o_.resync_agree_us) {
      ++pending_;
      pending_min_ = lo;
      pending_max_ = hi;
    } else {
      pending_ = 1;
      pending_min_ = pending_max_ = candidate;
      pending_first_device_ = device_us;
    }
    pending_last_device_ = device_us;
    if (pending_ >= o_.resync_after && satSub(device_us, pending_first_device_) >= o_.resync_span_us) {
      ++resyncs_;
      ++epoch_;
      offset_ = anchor_offset_ = pending_min_;
      last_device_us_ = anchor_device_us_ = device_us;
      pending_ = 0;
      return ClockObservation::kResynced;
    }
    return ClockObservation::kRejected;
  }

  /// The host time of a device instant with the current offset (saturating).
  int64_t toHost(int64_t device_us) const { return satAdd(device_us, offset_); }

  /// One observation; returns the host time of this device instant, or host_recv_us if it was rejected.
  int64_t update(int64_t device_us, int64_t host_recv_us) {
    return observe(device_us, host_recv_us) == ClockObservation::kRejected ? host_recv_us : toHost(device_us);
  }

  /// The stream restarted (new connection, device reset): the next observation sets the offset afresh.
  void reset() {
    have_ = false;
    pending_ = 0;
    ++epoch_;
  }
  bool started() const { return have_; }
  int64_t offset() const { return offset_; }
  /// Increments at every start, reset and resync: offsets of different epochs are unrelated.
  int64_t epoch() const { return epoch_; }
  int64_t rejected() const { return rejected_; }
  int64_t resyncs() const { return resyncs_; }
  const ClockMapOptions& options() const { return o_; }

 private:
  static constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
  static constexpr int64_t kMin = std::numeric_limits<int64_t>::min();
  void start(int64_t device_us, int64_t candidate) {
    have_ = true;
    offset_ = anchor_offset_ = candidate;
    last_device_us_ = anchor_device_us_ = device_us;
    pending_ = 0;
    ++epoch_;
  }
  ClockMapOptions o_;
  bool have_ = false;
  int64_t offset_ = 0;
  int64_t last_device_us_ = 0;
  int64_t anchor_offset_ = 0, anchor_device_us_ = 0;  // the last minimum: the offset rises from there
  int pending_ = 0;
  int64_t pending_min_ = 0, pending_max_ = 0, pending_first_device_ = 0, pending_last_device_ = 0;
  int64_t epoch_ = 0, rejected_ = 0, resyncs_ = 0;
};

/// Keeps a stream of stamps strictly increasing: a stamp at or before the previous one becomes previous + 1 us
/// (counted). The clock map lowers its offset when it sees a lower latency; early in a stream that step can exceed
/// the sample period.
class MonotonicStamps {
 public:
  int64_t next(int64_t t) {
    if (have_ && t <= last_) {
      ++held_;
      t = satAdd(last_, 1);
    }
    have_ = true;
    last_ = t;
    return t;
  }
  int64_t held() const { return held_; }

 private:
  bool have_ = false;
  int64_t last_ = 0, held_ = 0;
};

struct StamperOptions {
  /// After the first converge_us of device time of a stream (start, reset, resync), a change of the map's offset
  /// is not applied at once but slewed in at this rate, so stamps keep the device's spacing (1000 ppm: at most
  /// 1 us per ms of device time; a 0.6 ms correction takes 0.6 s). A rise is at most the map's max_drift, so it is
  /// followed at once in steady state; a lower offset (a lower latency seen) is what takes time.
  double slew = 1e-3;
  int64_t converge_us = 1000000;
  /// While a lower offset is slewed in, stamps trail: a stamp may be at most max_lag_us after its own sample's host
  /// upper bound. A lowering beyond that (the first second of a stream saw only late reads, e.g. a loaded machine
  /// after a reconnection) is stepped down to it at once (counted), and only the rest is slewed. The slew is for the
  /// phase of quantised reads (under 1 ms behind a 16 ms USB latency timer at 1 kHz).
  int64_t max_lag_us = 1000;
};

/// Stamps the samples that arrived together (one read) from their device times: every sample of the batch is
/// observed first, then all are stamped with the offset the whole batch gave (the minimum over it), so the samples
/// of a burst keep the device's spacing instead of piling up at the read's time. Rejected (wild) samples get their
/// host upper bound (the receive-time stamp). After the first converge_us of a stream, a change of the offset is
/// slewed in (StamperOptions::slew), never leaving a stamp more than max_lag_us after its own upper bound; the
/// stamps are kept strictly increasing (MonotonicStamps).
class BatchClockStamper {
 public:
  explicit BatchClockStamper(const ClockMapOptions& o, const StamperOptions& s = {}) : map_(o), s_(s) {}
  /// One sample of the batch: its device instant and the upper bound of its host time (from the receive time).
  void add(int64_t device_us, int64_t host_upper_us) {
    const ClockObservation r = map_.observe(device_us, host_upper_us);
    batch_.push_back({device_us, host_upper_us, r, map_.epoch(), map_.offset()});
  }
  /// The stamps of the samples added since the last finish(), in order.
  void finish(std::vector<int64_t>& stamps) {
    stamps.clear();
    for (const Obs& o : batch_) {
      int64_t t;
      if (o.r == ClockObservation::kRejected) {
        t = o.host_upper;
      } else {
        // The map's offset for this sample: the batch's final one, unless the map re-synchronised after it.
        const int64_t target = o.epoch == map_.epoch() ? map_.offset() : o.offset;
        if (!have_out_ || o.epoch != out_epoch_) {
          have_out_ = true;
          out_epoch_ = o.epoch;
          out_offset_ = target;
          epoch_start_ = o.device;
        } else if (satSub(o.device, epoch_start_) < s_.converge_us) {
          out_offset_ = target;
        } else {
          // Either way at most slew x the device time since the last sample: a batch read late carries the map's
          // whole rise over its span (max_drift x the batch), which applied at once would open one gap that wide.
          const int64_t step = satFromDouble(s_.slew * static_cast<double>(satAbsDiff(o.device, last_device_)));
          const int64_t limit = step > 0 ? step : 1;
          if (target >= out_offset_) {
            const int64_t raised = satAdd(out_offset_, limit);
            out_offset_ = raised < target ? raised : target;
          } else {
            const int64_t lowered = satSub(out_offset_, limit);
            out_offset_ = lowered > target ? lowered : target;
            if (out_offset_ > target) ++slewing_;
          }
          const int64_t latest = satAdd(satSub(o.host_upper, o.device), s_.max_lag_us);
          if (out_offset_ > latest) {
            out_offset_ = latest;
            ++stepped_;
          }
        }
        last_device_ = o.device;
        t = satAdd(o.device, out_offset_);
      }
      stamps.push_back(mono_.next(t));
    }
    batch_.clear();
  }
  /// The stream restarted: the next sample sets the offset afresh (stamps stay increasing).
  void reset() { map_.reset(); }
  const PassiveClockMap& map() const { return map_; }
  int64_t held() const { return mono_.held(); }
  /// Samples stamped while a lower offset was still being slewed in.
  int64_t slewing() const { return slewing_; }
  /// Samples at which a lowering beyond StamperOptions::max_lag_us was stepped in rather than slewed.
  int64_t stepped() const { return stepped_; }

 private:
  struct Obs {
    int64_t device, host_upper;
    ClockObservation r;
    int64_t epoch, offset;
  };
  PassiveClockMap map_;
  StamperOptions s_;
  MonotonicStamps mono_;
  std::vector<Obs> batch_;
  bool have_out_ = false;
  int64_t out_epoch_ = 0, out_offset_ = 0, epoch_start_ = 0, last_device_ = 0, slewing_ = 0, stepped_ = 0;
};

/// The host clock for stamps: a monotonic clock plus an epoch offset taken from the wall clock at the first reading,
/// then slewed toward the wall clock at most max_slew (checked every check_us of monotonic time). A step of the wall
/// clock never reorders stamps: it is absorbed at max_slew (500 ppm: a 1 s step in 2000 s). Pure: both clocks'
/// readings are passed in.
class HostClockSlew {
 public:
  explicit HostClockSlew(double max_slew = 5e-4, int64_t check_us = 100000) : slew_(max_slew), check_us_(check_us) {}
  /// us since the epoch for a monotonic reading; wall() is called only when the offset is (re)checked.
  template <class Wall>
  int64_t now(int64_t mono_us, Wall&& wall) {
    if (!init_) {
      init_ = true;
      offset_ = satSub(wall(), mono_us);
      last_check_ = mono_us;
    } else if (satSub(mono_us, last_check_) >= check_us_) {
      const int64_t target = satSub(wall(), mono_us);
      const int64_t max_step = satFromDouble(slew_ * static_cast<double>(satSub(mono_us, last_check_)));
      const int64_t d = satSub(target, offset_);
      offset_ = satAdd(offset_, d > max_step ? max_step : d < -max_step ? -max_step : d);
      last_check_ = mono_us;
    }
    return satAdd(mono_us, offset_);
  }

 private:
  double slew_;
  int64_t check_us_;
  bool init_ = false;
  int64_t offset_ = 0, last_check_ = 0;
};

}  // namespace mocart
