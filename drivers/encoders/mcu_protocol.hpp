// mocart's encoder microcontroller protocol (docs/encoder_protocol.md, firmware/encoder_teensy/). Pure parser.
// Little-endian frame of 23 bytes:
//   0  u8[2] sync 0xA5 0x5A | 2 u8 type (1 = counts) | 3 u8 payload length (17)
//   4  u32 sequence | 8 u32 device time, us (wraps every 71.6 min) | 12 i32 left count | 16 i32 right count
//   20 u8 flags (bit 0 left fault, bit 1 right fault, bit 2 reset: first frame after boot)
//   21 u16 CRC-16/CCITT-FALSE over bytes 2..20
// Both counts are latched in the same interrupt. After garbage or a bad CRC the parser slides by one byte.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace mocart::drivers {

struct McuCounts {
  uint32_t seq = 0;
  uint32_t device_time_us = 0;
  int32_t left = 0, right = 0;
  uint8_t flags = 0;       ///< McuParser::kFlag*
  size_t bytes_after = 0;  ///< bytes of the fed chunk after this frame
};

struct McuCounters {
  int64_t frames = 0;
  int64_t crc_errors = 0;
  int64_t skipped_bytes = 0;
  int64_t unknown_types = 0;  ///< well-formed frames of a type this driver does not know (skipped by length)
};

class McuParser {
 public:
  static constexpr uint8_t kSync0 = 0xA5, kSync1 = 0x5A, kTypeCounts = 1, kCountsLen = 17;
  static constexpr size_t kMaxPayload = 64;
  /// Bits of McuCounts::flags.
  static constexpr uint8_t kFlagLeftFault = 1, kFlagRightFault = 2, kFlagReset = 4;
  void feed(const uint8_t* data, size_t n, std::vector<McuCounts>& out);
  const McuCounters& counters() const { return c_; }

 private:
  std::vector<uint8_t> buf_;
  McuCounters c_;
};

std::array<uint8_t, 23> encodeMcuCounts(const McuCounts& c);

}  // namespace mocart::drivers
