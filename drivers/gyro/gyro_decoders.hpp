// Gyro protocol decoders: device bytes -> mocart.gyro_t on GYRO. Timestamps: the devices have no clock, so
// utime = receive time of the frame's last byte minus the frame's time on the wire (bytes x 10 / baud).
#pragma once

#include "dsp3000.hpp"
#include "kvh_format_a.hpp"

#include "mocart/device_config.hpp"
#include "mocart/drivers/device.hpp"

#include <memory>

namespace mocart::drivers {

class KvhADecoder : public ByteDecoder {
 public:
  explicit KvhADecoder(const GyroDeviceConfig& c);
  void decode(const uint8_t* data, size_t n, int64_t recv_utime, std::vector<Outgoing>& out) override;
  Counters counters() const override;
  int64_t errors() const override { return p_.counters().crc_errors; }
  int64_t seqGaps() const override { return p_.counters().seq_gaps; }

 private:
  KvhFormatAParser p_;
  int axis_;
  double sign_, scale_, rate_hz_, byte_us_;
  bool delta_;
  int last_seq_ = -1;
  int64_t seq_ = 0, invalid_ = 0;
  std::vector<KvhAFrame> frames_;
};

class Dsp3000Decoder : public ByteDecoder {
 public:
  explicit Dsp3000Decoder(const GyroDeviceConfig& c);
  void decode(const uint8_t* data, size_t n, int64_t recv_utime, std::vector<Outgoing>& out) override;
  Counters counters() const override;
  int64_t errors() const override { return p_.counters().bad_lines; }
  int64_t seqGaps() const override { return 0; }  // the ASCII output has no sequence number
  Dsp3000Mode mode() const { return mode_; }

 private:
  Dsp3000Parser p_;
  Dsp3000Mode mode_;
  double sign_, rate_hz_, byte_us_;
  bool have_prev_ = false;
  double prev_integrated_deg_ = 0;
  int64_t seq_ = 0, invalid_ = 0;
  std::vector<Dsp3000Line> lines_;
};

/// The decoder for a configuration (throws std::invalid_argument for an unknown protocol).
std::unique_ptr<ByteDecoder> makeGyroDecoder(const GyroDeviceConfig& c);
int defaultGyroBaud(const GyroDeviceConfig& c);

}  // namespace mocart::drivers
