// Gyro protocol decoders: device bytes -> mocart.gyro_t on GYRO. Timestamps: the devices output at a fixed rate,
// so the output slot index times the configured period is a device clock (KVH Format A: the 7-bit sequence counter,
// unwrapped; DSP-3000: the line index, bad lines included). It is mapped to host time with the passive
// minimum-latency clock map, whose observations are the receive-time upper bounds (receive time of the read minus
// the wire time of the frame and of the bytes after it), so bursts, USB latency and garbage never bend the stamps.
#pragma once

#include "dsp3000.hpp"
#include "kvh_format_a.hpp"

#include "mocart/core/clock_sync.hpp"
#include "mocart/device_config.hpp"
#include "mocart/drivers/device.hpp"

#include <memory>

namespace mocart::drivers {

/// What both gyro decoders share: the samples of one read are collected, then stamped together on the host clock
/// (BatchClockStamper), numbered and sent; the stamping counters.
class GyroBatchDecoder : public ByteDecoder {
 protected:
  explicit GyroBatchDecoder(const GyroDeviceConfig& c);
  /// Observes a sample taken before t_sent (host upper bound) and keeps it for this read's batch.
  void add(StampedGyro s, int64_t t_sent);
  /// Stamps, numbers and sends the batch; clears it.
  void emit(std::vector<Outgoing>& out);
  /// invalid_samples and the clock counters (after the protocol's own).
  void appendCounters(Counters& c) const;
  BatchClockStamper stamper_;
  int64_t invalid_ = 0;

 private:
  int64_t seq_ = 0;
  std::vector<StampedGyro> batch_;  // this read's samples, stamped when the batch is complete
  std::vector<int64_t> stamps_;
};

class KvhADecoder : public GyroBatchDecoder {
 public:
  explicit KvhADecoder(const GyroDeviceConfig& c);
  void decode(const uint8_t* data, size_t n, int64_t recv_utime, std::vector<Outgoing>& out) override;
  Counters counters() const override;
  int64_t errors() const override { return p_.counters().crc_errors; }
  int64_t seqGaps() const override { return p_.counters().seq_gaps + wrap_gaps_; }
  void streamRestarted() override;

 private:
  KvhFormatAParser p_;
  int axis_;
  double sign_, scale_, rate_hz_, period_us_, byte_us_;
  bool delta_;
  int last_seq_ = -1;
  int64_t ticks_ = 0;        // device clock in output periods: the sequence counter unwrapped
  int64_t wrap_gaps_ = 0;    // frames lost in whole 128-frame wraps, found from the bytes on the wire
  int64_t wraps_found_ = 0;  // times that happened
  std::vector<KvhAFrame> frames_;
};

class Dsp3000Decoder : public GyroBatchDecoder {
 public:
  explicit Dsp3000Decoder(const GyroDeviceConfig& c);
  void decode(const uint8_t* data, size_t n, int64_t recv_utime, std::vector<Outgoing>& out) override;
  Counters counters() const override;
  int64_t errors() const override { return p_.counters().bad_lines; }
  int64_t seqGaps() const override { return 0; }  // the ASCII output has no sequence number
  Dsp3000Mode mode() const { return mode_; }
  void streamRestarted() override;

 private:
  Dsp3000Parser p_;
  Dsp3000Mode mode_;
  double sign_, rate_hz_, period_us_, byte_us_;
  bool have_prev_ = false, have_ticks_ = false;
  double prev_integrated_rad_ = 0;  // the previous integrated angle (signed, rad)
  int64_t ticks_ = 0;               // device clock in output periods: the line index, bad lines included
  std::vector<Dsp3000Line> lines_;
};

/// The decoder for a configuration (throws std::invalid_argument for an unknown protocol).
std::unique_ptr<ByteDecoder> makeGyroDecoder(const GyroDeviceConfig& c);
int defaultGyroBaud(const GyroDeviceConfig& c);

}  // namespace mocart::drivers
