// Encoder decoders: device bytes -> mocart.encoders_t on ENCODERS. Counts are unwrapped from 32 bits into 64-bit
// cumulative counts; device clocks are unwrapped and mapped to host time with the passive minimum-latency map.
#pragma once

#include "linux_counter.hpp"
#include "mcu_protocol.hpp"

#include "mocart/core/clock_sync.hpp"
#include "mocart/device_config.hpp"
#include "mocart/drivers/device.hpp"

#include <memory>

namespace mocart::drivers {

/// Builds encoders_t messages from wrapped counts: unwrapping, signs, sequence.
class EncoderMessageBuilder {
 public:
  EncoderMessageBuilder(int left_sign, int right_sign) : ls_(left_sign), rs_(right_sign) {}
  Outgoing make(int64_t utime, int64_t device_utime, int64_t recv_utime, uint32_t left, uint32_t right, int32_t flags);
  /// The device restarted: its counters start again from zero; keep the cumulative counts continuous.
  void deviceReset();

 private:
  int ls_, rs_;
  Unwrap32 ul_, ur_;
  int64_t base_l_ = 0, base_r_ = 0, last_l_ = 0, last_r_ = 0, seq_ = 0;
};

class McuDecoder : public ByteDecoder {
 public:
  explicit McuDecoder(const EncoderDeviceConfig& c);
  void decode(const uint8_t* data, size_t n, int64_t recv_utime, std::vector<Outgoing>& out) override;
  Counters counters() const override;
  int64_t errors() const override { return p_.counters().crc_errors; }
  int64_t seqGaps() const override { return gaps_; }
  void streamRestarted() override;

 private:
  McuParser p_;
  EncoderMessageBuilder b_;
  Unwrap32 clock_;
  PassiveClockMap map_;
  double byte_us_;
  int64_t last_seq_ = -1, gaps_ = 0, resets_ = 0, faults_ = 0;
  std::vector<McuCounts> frames_;
};

/// /dev/counterN events: one record per watched count per event, same timestamp for the counts latched together.
class CounterEventDecoder : public ByteDecoder {
 public:
  explicit CounterEventDecoder(const EncoderDeviceConfig& c);
  void decode(const uint8_t* data, size_t n, int64_t recv_utime, std::vector<Outgoing>& out) override;
  Counters counters() const override;
  int64_t errors() const override { return p_.errorEvents() + unpaired_; }
  int64_t seqGaps() const override { return 0; }
  void streamRestarted() override { map_.reset(); }

 private:
  CounterEventParser p_;
  EncoderMessageBuilder b_;
  PassiveClockMap map_;
  int left_id_, right_id_;
  bool have_left_ = false;
  CounterEvent pending_;
  int64_t unpaired_ = 0;
  std::vector<CounterEvent> ev_;
};

/// Lines "<left> <right>\n" from the sysfs poller, stamped with the poll's host time.
class SysfsDecoder : public ByteDecoder {
 public:
  explicit SysfsDecoder(const EncoderDeviceConfig& c) : b_(c.left_sign, c.right_sign) {}
  void decode(const uint8_t* data, size_t n, int64_t recv_utime, std::vector<Outgoing>& out) override;
  Counters counters() const override { return {{"bad_lines", p_.badLines()}}; }
  int64_t errors() const override { return p_.badLines(); }
  int64_t seqGaps() const override { return 0; }

 private:
  SysfsLineParser p_;
  EncoderMessageBuilder b_;
  std::vector<SysfsCounts> c_;
};

/// The decoder of a configuration: McuDecoder (source serial), CounterEventDecoder (linux_counter with a chardev) or
/// SysfsDecoder (linux_counter, sysfs polled).
std::unique_ptr<ByteDecoder> makeEncoderDecoder(const EncoderDeviceConfig& c);

/// "countN" -> N (the count's index: the parent of its component in counter events).
int countIndex(const std::string& name);

}  // namespace mocart::drivers
