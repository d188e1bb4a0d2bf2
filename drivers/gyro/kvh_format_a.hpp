// KVH binary "Format A" (DSP-1760, 1750/1725 IMUs): 36-byte big-endian frames. Pure parser: bytes in, frames out.
//   u32 header 0xFE81FF55 | f32 gyro x,y,z (rate or delta angle) | f32 accel x,y,z | u8 status (bits 0-2 gyro
//   x,y,z valid, bits 4-6 accel valid) | u8 sequence 0..127 | i16 temperature | u32 CRC-32/MPEG-2 over bytes 0..31
// After garbage or a bad CRC the parser slides by one byte, never a whole frame, so no good frame is lost.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace mocart::drivers {

struct KvhAFrame {
  std::array<float, 3> gyro{};   ///< rad/s or rad (device setting), device axes
  std::array<float, 3> accel{};  ///< g (reserved on the DSP-1760)
  uint8_t status = 0;
  uint8_t seq = 0;            ///< 0..127, wrapping
  int16_t temperature_c = 0;  ///< deg C
  size_t bytes_after = 0;     ///< bytes of the fed chunk after this frame's last byte (for timestamps)
  /// Bytes consumed from the end of the previous good frame (or the start of the stream) to the end of this one:
  /// 36 for back-to-back frames; garbage and bad frames still occupied their time on the wire.
  uint64_t wire_bytes = 0;
  bool gyroValid(int axis) const { return (status >> axis) & 1; }
};

struct KvhACounters {
  int64_t frames = 0;         ///< good frames
  int64_t crc_errors = 0;     ///< candidate frames with the header but a bad CRC
  int64_t skipped_bytes = 0;  ///< bytes dropped while looking for a header
  int64_t seq_gaps = 0;       ///< frames missing according to the 7-bit sequence
};

class KvhFormatAParser {
 public:
  static constexpr size_t kFrameSize = 36;
  static constexpr uint32_t kHeader = 0xFE81FF55u;
  /// Appends every complete good frame in the bytes seen so far to out.
  void feed(const uint8_t* data, size_t n, std::vector<KvhAFrame>& out);
  const KvhACounters& counters() const { return c_; }
  /// A new connection: drop any partial frame and forget the sequence (the counters stay).
  void reset() {
    buf_.clear();
    last_seq_ = -1;
    wire_bytes_ = 0;
  }

 private:
  std::vector<uint8_t> buf_;
  int last_seq_ = -1;
  uint64_t wire_bytes_ = 0;  // consumed since the end of the last good frame
  KvhACounters c_;
};

/// Encodes a frame (for the fake device and tests).
std::array<uint8_t, 36> encodeKvhA(const KvhAFrame& f);

}  // namespace mocart::drivers
