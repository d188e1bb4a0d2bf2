// The Qualisys QTM real-time protocol (little-endian port 22223). Pure: bytes in, packets and frames out, and the
// encoders the fake server uses.
//   packet = u32 size (including this 8-byte header) | u32 type (0 error, 1 command, 2 XML, 3 data, 4 no more data,
//            6 event) | payload (commands, errors and XML are NUL-terminated strings)
//   data   = u64 timestamp (us) | u32 frame number | u32 component count | components
//   component = u32 size (including its 8-byte header) | u32 type | body
//   3D (1)          = u32 marker count | u16 2D drop rate | u16 out-of-sync rate | f32 x,y,z (mm) per marker
//   3DRes (9)       = ... | f32 x,y,z,residual
//   3DNoLabels (2)  = ... | f32 x,y,z | u32 id
// NaN coordinates mean "not seen". Components of other types are skipped by their size.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mocart::drivers {

enum class QtmPacketType : uint32_t { kError = 0, kCommand = 1, kXml = 2, kData = 3, kNoMoreData = 4, kEvent = 6 };
enum class QtmComponent : uint32_t { k3d = 1, k3dNoLabels = 2, k3dRes = 9 };

struct QtmPacket {
  uint32_t type = 0;
  std::vector<uint8_t> payload;
  size_t bytes_after = 0;
  std::string text() const;  ///< payload as a string without the trailing NUL
};

/// Splits a TCP byte stream into packets. A packet header claiming less than 8 or more than max bytes is a
/// protocol error: TCP has no resynchronisation, so the caller must reconnect (error() tells).
class QtmPacketReader {
 public:
  static constexpr uint32_t kMaxPacket = 16u << 20;
  void feed(const uint8_t* data, size_t n, std::vector<QtmPacket>& out);
  bool error() const { return error_; }
  void reset() {
    buf_.clear();
    error_ = false;
  }

 private:
  std::vector<uint8_t> buf_;
  bool error_ = false;
};

struct QtmMarker {
  float x_mm = 0, y_mm = 0, z_mm = 0;
  float residual_mm = -1;  ///< < 0 unknown
  uint32_t id = 0;         ///< 3DNoLabels id; else the index
};

struct QtmFrame {
  uint64_t timestamp_us = 0;
  uint32_t frame_number = 0;
  bool has_markers = false;
  QtmComponent component = QtmComponent::k3d;
  std::vector<QtmMarker> markers;
  int skipped_components = 0;  ///< of types not used here
};

/// Parses a data packet's payload; false if it is malformed (sizes inconsistent).
bool parseQtmData(const std::vector<uint8_t>& payload, QtmFrame& out);
/// Marker labels in stream order from the XML of "GetParameters 3D" (<The_3D><Label><Name>...</Name>).
std::vector<std::string> parseQtm3dLabels(const std::string& xml);

std::vector<uint8_t> encodeQtmPacket(QtmPacketType type, const std::vector<uint8_t>& payload);
std::vector<uint8_t> encodeQtmString(QtmPacketType type, const std::string& s);
/// A data packet with one marker component (and optionally an extra component of another type to be skipped).
std::vector<uint8_t> encodeQtmData(const QtmFrame& f, bool extra_unknown_component);
std::string qtm3dParametersXml(const std::vector<std::string>& labels, double frequency_hz);

}  // namespace mocart::drivers
