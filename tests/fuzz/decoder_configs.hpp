// The decoder configurations the decoder fuzz targets pick with their first input byte; the driver golden
// (driver_golden.cpp) replays the committed seeds with the same configurations.
#pragma once

#include "encoder_decoders.hpp"
#include "gyro_decoders.hpp"
#include "mocap_decoders.hpp"

#include <cstdint>
#include <memory>

namespace mocart::fuzz {

inline GyroDeviceConfig gyroConfigFor(uint8_t c) {
  GyroDeviceConfig cfg;
  cfg.protocol = (c & 1) ? "dsp3000" : "kvh_format_a";
  cfg.axis = (c >> 1) % 3 == 0 ? "x" : (c >> 1) % 3 == 1 ? "y" : "z";
  cfg.sign = (c & 8) ? -1 : 1;
  cfg.units = (c & 16) ? "deg" : "rad";
  cfg.output = (c & 32) ? "delta_angle" : "rate";
  cfg.dsp3000_mode = (c >> 6) == 0 ? "rate" : (c >> 6) == 1 ? "incremental" : "integrated";
  cfg.rate_hz = (c & 4) ? 0 : 100000;  // the default, and the largest the config accepts
  cfg.baud = (c & 2) ? 0 : 1;          // the default, and the smallest
  return cfg;
}

inline EncoderDeviceConfig encoderConfigFor(uint8_t c) {
  EncoderDeviceConfig cfg;
  cfg.left_sign = (c & 4) ? -1 : 1;
  cfg.right_sign = (c & 8) ? -1 : 1;
  cfg.baud = (c & 16) ? 1 : 115200;
  cfg.max_clock_drift = (c & 32) ? 0.0 : 0.01;
  cfg.left_count = (c & 64) ? "count0" : "count7";
  cfg.right_count = (c & 128) ? "count1" : "countx";
  return cfg;
}

/// Byte c % 3 picks the decoder: the mocart board, Linux counter events, sysfs lines.
inline std::unique_ptr<drivers::ByteDecoder> encoderDecoderFor(uint8_t c) {
  const EncoderDeviceConfig cfg = encoderConfigFor(c);
  switch (c % 3) {
    case 0: return std::make_unique<drivers::McuDecoder>(cfg);
    case 1: return std::make_unique<drivers::CounterEventDecoder>(cfg);
    default: return std::make_unique<drivers::SysfsDecoder>(cfg);
  }
}

inline MocapDeviceConfig mocapConfigFor(uint8_t c) {
  MocapDeviceConfig cfg;
  cfg.rotation_rpy_deg = {(c & 1) ? 90.0 : 0.0, (c & 2) ? -360.0 : 0.0, (c & 4) ? 45.0 : 0.0};
  cfg.translation_m = {(c & 8) ? 1000.0 : 0.0, (c & 16) ? -1000.0 : 0.0, 0.5};
  cfg.max_clock_drift = (c & 32) ? 0.0 : 0.01;
  return cfg;
}

}  // namespace mocart::fuzz
