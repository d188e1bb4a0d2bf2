// The byte helpers of every device protocol, fake device, fuzz seed, the log reader and the wire check: fixed-width
// integers and IEEE floats read from and written to byte buffers, big- and little-endian. Pure (standard library only).
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

namespace mocart {

inline uint16_t be16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }
inline uint32_t be32(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}
inline uint64_t be64(const uint8_t* p) { return (uint64_t(be32(p)) << 32) | be32(p + 4); }
inline uint16_t le16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
inline uint32_t le32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
inline uint64_t le64(const uint8_t* p) { return uint64_t(le32(p)) | (uint64_t(le32(p + 4)) << 32); }

inline void putBe16(uint8_t* p, uint16_t v) { p[0] = uint8_t(v >> 8), p[1] = uint8_t(v); }
inline void putBe32(uint8_t* p, uint32_t v) {
  p[0] = uint8_t(v >> 24), p[1] = uint8_t(v >> 16), p[2] = uint8_t(v >> 8), p[3] = uint8_t(v);
}
inline void putBe64(uint8_t* p, uint64_t v) { putBe32(p, uint32_t(v >> 32)), putBe32(p + 4, uint32_t(v)); }
inline void putLe16(uint8_t* p, uint16_t v) { p[0] = uint8_t(v), p[1] = uint8_t(v >> 8); }
inline void putLe32(uint8_t* p, uint32_t v) {
  p[0] = uint8_t(v), p[1] = uint8_t(v >> 8), p[2] = uint8_t(v >> 16), p[3] = uint8_t(v >> 24);
}
inline void putLe64(uint8_t* p, uint64_t v) { putLe32(p, uint32_t(v)), putLe32(p + 4, uint32_t(v >> 32)); }

inline uint32_t floatBits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}
inline float bitsFloat(uint32_t u) {
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
inline float beFloat(const uint8_t* p) { return bitsFloat(be32(p)); }
inline float leFloat(const uint8_t* p) { return bitsFloat(le32(p)); }
inline void putBeFloat(uint8_t* p, float f) { putBe32(p, floatBits(f)); }
inline void putLeFloat(uint8_t* p, float f) { putLe32(p, floatBits(f)); }

/// Appending to a growing buffer (packets whose size is known at the end).
inline void appendLe16(std::vector<uint8_t>& b, uint16_t v) {
  b.resize(b.size() + 2);
  putLe16(&b[b.size() - 2], v);
}
inline void appendLe32(std::vector<uint8_t>& b, uint32_t v) {
  b.resize(b.size() + 4);
  putLe32(&b[b.size() - 4], v);
}
inline void appendLe64(std::vector<uint8_t>& b, uint64_t v) {
  b.resize(b.size() + 8);
  putLe64(&b[b.size() - 8], v);
}
inline void appendLeFloat(std::vector<uint8_t>& b, float f) { appendLe32(b, floatBits(f)); }

}  // namespace mocart
