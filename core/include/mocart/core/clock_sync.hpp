// Device clocks mapped to host time. Pure: times are passed in.
#pragma once

#include <cstdint>
#include <limits>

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
      acc_ += static_cast<int32_t>(v - last_);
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

/// Passive minimum-latency clock mapping (Olson, IROS 2010): host = device + offset, where the offset follows the
/// lowest observed (host receive - device time) and may drift up at a bounded rate, so transport latency spikes
/// never pull timestamps late and a slowly drifting device clock is followed.
class PassiveClockMap {
 public:
  /// max_drift: the largest relative rate between the clocks (e.g. 1e-4 = 100 ppm).
  explicit PassiveClockMap(double max_drift = 1e-4) : max_drift_(max_drift) {}
  /// One observation; returns the host time of this device instant.
  int64_t update(int64_t device_us, int64_t host_recv_us) {
    const int64_t candidate = host_recv_us - device_us;
    if (!have_) {
      have_ = true;
      offset_ = candidate;
    } else {
      const double dt = static_cast<double>(device_us - last_device_us_);
      const int64_t allowed = offset_ + static_cast<int64_t>(max_drift_ * (dt > 0 ? dt : -dt));
      offset_ = candidate < allowed ? candidate : allowed;
    }
    last_device_us_ = device_us;
    return device_us + offset_;
  }
  bool started() const { return have_; }

 private:
  double max_drift_;
  bool have_ = false;
  int64_t offset_ = 0;
  int64_t last_device_us_ = 0;
};

}  // namespace mocart
