// The Linux counter subsystem (drivers/counter): sysfs count files polled, or /dev/counterN events.
// Pure parts: the 24-byte struct counter_event records, and the text the sysfs poller produces.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mocart::drivers {

/// One struct counter_event (linux/counter.h): u64 timestamp (CLOCK_MONOTONIC ns), u64 value,
/// counter_watch {component {type, scope, parent, id}, event, channel}, u8 status; 24 bytes with padding.
struct CounterEvent {
  uint64_t timestamp_ns = 0;
  uint64_t value = 0;
  uint8_t component_type = 0, scope = 0, parent = 0, id = 0, event = 0, channel = 0, status = 0;
  size_t bytes_after = 0;
};

/// Byte offsets of the fields of struct counter_event (the 24-byte record with its padding); the backend, which
/// includes <linux/counter.h>, checks them against the kernel's struct at compile time.
struct CounterEventLayout {
  static constexpr size_t kTimestamp = 0, kValue = 8, kComponentType = 16, kComponentScope = 17, kComponentParent = 18,
                          kComponentId = 19, kEvent = 20, kChannel = 21, kStatus = 22;
};

class CounterEventParser {
 public:
  static constexpr size_t kRecord = 24;
  void feed(const uint8_t* data, size_t n, std::vector<CounterEvent>& out);
  int64_t events() const { return events_; }
  int64_t errorEvents() const { return errors_; }  ///< events whose status (errno) is non-zero

 private:
  std::vector<uint8_t> buf_;
  int64_t events_ = 0, errors_ = 0;
};

std::vector<uint8_t> encodeCounterEvent(const CounterEvent& e);

/// The sysfs poller's record: "<left> <right>\n" as read from the two count files.
struct SysfsCounts {
  uint64_t left = 0, right = 0;
  size_t bytes_after = 0;
};

class SysfsLineParser {
 public:
  void feed(const uint8_t* data, size_t n, std::vector<SysfsCounts>& out);
  int64_t badLines() const { return bad_; }

 private:
  std::string line_;
  int64_t bad_ = 0;
};

}  // namespace mocart::drivers
