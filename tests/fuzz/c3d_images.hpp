// Small hand-made Intel C3D images (an int16-format and a float-format file: 2 markers, 2 analog channels, 3
// frames, one header event, every parameter type), for the converter's unit tests (tests/unit/test_c3d_processor.cpp)
// and the fuzz seeds (make_seeds.cpp). Laid out by the C3D user guide, written byte by byte (no library).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace mocart::fuzz::c3d_images {

constexpr size_t kParams = 512;  // block 2
constexpr size_t kData = 1024;   // block 3
constexpr int kPoints = 2;       // markers per frame
constexpr int kAnalogWords = 4;  // 2 channels x 2 samples per frame
constexpr int kFrames = 3;
constexpr float kRateHz = 100.0f;
constexpr float kEventS = 0.25f;  // the one header event

/// A little-endian (Intel) image writer.
struct Image {
  std::vector<uint8_t> b;
  void i16(size_t o, int v) {
    b[o] = static_cast<uint8_t>(v & 0xFF);
    b[o + 1] = static_cast<uint8_t>((v >> 8) & 0xFF);
  }
  void f32(size_t o, float v) { std::memcpy(&b[o], &v, 4); }
  size_t pos = kParams + 4;
  /// A group (id < 0) or parameter record; returns the offset of its values.
  size_t record(const std::string& name, int id, int type, const std::vector<int>& dims, size_t value_bytes,
                bool last = false) {
    b[pos] = static_cast<uint8_t>(name.size());
    b[pos + 1] = static_cast<uint8_t>(static_cast<int8_t>(id));
    std::memcpy(&b[pos + 2], name.data(), name.size());
    const size_t off = pos + 2 + name.size();
    size_t body = id < 0 ? 1 : 2 + dims.size() + value_bytes + 1;  // descriptions empty
    i16(off, last ? 0 : static_cast<int>(2 + body));
    size_t vals = 0;
    if (id > 0) {
      b[off + 2] = static_cast<uint8_t>(static_cast<int8_t>(type));
      b[off + 3] = static_cast<uint8_t>(dims.size());
      for (size_t d = 0; d < dims.size(); ++d) b[off + 4 + d] = static_cast<uint8_t>(dims[d]);
      vals = off + 4 + dims.size();
    }
    pos = off + 2 + body;
    return vals;
  }
};

/// A minimal Intel C3D: 2 markers, 2 analog channels at twice the point rate, 3 frames, one header event.
inline std::vector<uint8_t> makeIntel(bool float_data) {
  Image m{std::vector<uint8_t>(kData + 512, 0)};
  const float scale = float_data ? -0.1f : 0.1f;
  m.b[0] = 2;
  m.b[1] = 0x50;
  m.i16(2, kPoints);
  m.i16(4, kAnalogWords);
  m.i16(6, 1);
  m.i16(8, kFrames);
  m.i16(10, 10);
  m.f32(12, scale);
  m.i16(16, 3);
  m.i16(18, 2);
  m.f32(20, kRateHz);
  m.i16(298, 12345);
  m.i16(300, 1);
  m.f32(304, kEventS);
  m.b[376] = 1;
  std::memcpy(&m.b[396], "LHS ", 4);
  m.b[kParams] = 1;
  m.b[kParams + 1] = 0x50;
  m.b[kParams + 2] = 1;
  m.b[kParams + 3] = 84;
  m.record("POINT", -1, 0, {}, 0);
  m.i16(m.record("USED", 1, 2, {}, 2), kPoints);
  m.f32(m.record("SCALE", 1, 4, {}, 4), scale);
  m.f32(m.record("RATE", 1, 4, {}, 4), kRateHz);
  m.i16(m.record("DATA_START", 1, 2, {}, 2), 3);
  m.i16(m.record("FRAMES", 1, 2, {}, 2), kFrames);
  std::memcpy(&m.b[m.record("LABELS", 1, -1, {4, 2}, 8)], "HEELTOE ", 8);
  std::memcpy(&m.b[m.record("UNITS", 1, -1, {2}, 2)], "mm", 2);
  m.record("ANALOG", -2, 0, {}, 0);
  m.i16(m.record("USED", 2, 2, {}, 2), 2);
  m.f32(m.record("RATE", 2, 4, {}, 4), 2 * kRateHz);
  const size_t s = m.record("SCALE", 2, 4, {2}, 8);
  m.f32(s, 0.5f);
  m.f32(s + 4, -2.0f);
  const size_t o = m.record("OFFSET", 2, 2, {2}, 4);
  m.i16(o, 0);
  m.i16(o + 2, -3);
  m.f32(m.record("GEN_SCALE", 2, 4, {}, 4), 1.0f);
  m.b[m.record("BYTES", 2, 1, {2}, 2, true)] = 0x12;  // int8 values, never swapped; the last record (offset 0)
  // Data: per frame 2 x (x, y, z, residual/camera) then 4 analog words.
  size_t w = kData;
  for (int f = 0; f < kFrames; ++f) {
    for (int p = 0; p < kPoints; ++p) {
      for (int k = 0; k < 3; ++k) {
        const int v = 100 * (f + 1) + 10 * p + k;  // int16 units of the scale, or mm
        if (float_data) {
          m.f32(w, static_cast<float>(v) * 0.1f);
        } else {
          m.i16(w, v);
        }
        w += float_data ? 4 : 2;
      }
      const int cam_res = p == 1 && f == 1 ? -1 : (0x03 << 8) | 7;  // marker 2 unseen in frame 2
      if (float_data) {
        m.f32(w, static_cast<float>(cam_res));
      } else {
        m.i16(w, cam_res);
      }
      w += float_data ? 4 : 2;
    }
    for (int a = 0; a < kAnalogWords; ++a) {
      if (float_data) {
        m.f32(w, 1.5f * static_cast<float>(a - f));
      } else {
        m.i16(w, 1000 * (a - f));
      }
      w += float_data ? 4 : 2;
    }
  }
  return m.b;
}

}  // namespace mocart::fuzz::c3d_images
