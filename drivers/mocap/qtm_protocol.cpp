#include "qtm_protocol.hpp"

#include <cmath>
#include <cstring>

namespace mocart::drivers {

namespace {
uint32_t le32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
uint64_t le64(const uint8_t* p) { return uint64_t(le32(p)) | (uint64_t(le32(p + 4)) << 32); }
float leFloat(const uint8_t* p) {
  const uint32_t u = le32(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
void put32(std::vector<uint8_t>& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(uint8_t(v >> (8 * i)));
}
void putFloat(std::vector<uint8_t>& b, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  put32(b, u);
}
void set32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = uint8_t(v >> (8 * i));
}
}  // namespace

std::string QtmPacket::text() const {
  std::string s(payload.begin(), payload.end());
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

void QtmPacketReader::feed(const uint8_t* data, size_t n, std::vector<QtmPacket>& out) {
  if (error_) return;
  buf_.insert(buf_.end(), data, data + n);
  size_t pos = 0;
  while (buf_.size() - pos >= 8) {
    const uint32_t size = le32(&buf_[pos]);
    if (size < 8 || size > kMaxPacket) {
      error_ = true;
      break;
    }
    if (buf_.size() - pos < size) break;
    QtmPacket p;
    p.type = le32(&buf_[pos + 4]);
    p.payload.assign(buf_.begin() + static_cast<long>(pos + 8), buf_.begin() + static_cast<long>(pos + size));
    pos += size;
    p.bytes_after = buf_.size() - pos;
    out.push_back(std::move(p));
  }
  buf_.erase(buf_.begin(), buf_.begin() + static_cast<long>(pos));
}

bool parseQtmData(const std::vector<uint8_t>& d, QtmFrame& f) {
  if (d.size() < 16) return false;
  f.timestamp_us = le64(d.data());
  f.frame_number = le32(d.data() + 8);
  const uint32_t count = le32(d.data() + 12);
  size_t pos = 16;
  for (uint32_t c = 0; c < count; ++c) {
    if (d.size() - pos < 8) return false;
    const uint32_t size = le32(&d[pos]);
    const uint32_t type = le32(&d[pos + 4]);
    if (size < 8 || size > d.size() - pos) return false;
    const uint8_t* body = d.data() + pos + 8;  // may be one past the end when the body is empty
    const size_t body_len = size - 8;
    const bool known = type == 1 || type == 2 || type == 9;
    if (!known || f.has_markers) {
      ++f.skipped_components;
    } else {
      if (body_len < 8) return false;
      const uint32_t markers = le32(body);
      const size_t stride = type == 1 ? 12 : 16;
      if (body_len < 8 + static_cast<size_t>(markers) * stride) return false;
      f.component = static_cast<QtmComponent>(type);
      f.has_markers = true;
      f.markers.resize(markers);
      for (uint32_t i = 0; i < markers; ++i) {
        const uint8_t* m = body + 8 + i * stride;
        QtmMarker& q = f.markers[i];
        q.x_mm = leFloat(m);
        q.y_mm = leFloat(m + 4);
        q.z_mm = leFloat(m + 8);
        q.id = i;
        if (type == 9) q.residual_mm = leFloat(m + 12);
        if (type == 2) q.id = le32(m + 12);
      }
    }
    pos += size;
  }
  return true;
}

std::vector<std::string> parseQtm3dLabels(const std::string& xml) {
  std::vector<std::string> labels;
  const size_t start = xml.find("<The_3D>");
  if (start == std::string::npos) return labels;
  const size_t end = xml.find("</The_3D>", start);
  size_t pos = start;
  for (;;) {
    const size_t l = xml.find("<Label>", pos);
    if (l == std::string::npos || (end != std::string::npos && l > end)) break;
    const size_t n0 = xml.find("<Name>", l);
    const size_t n1 = xml.find("</Name>", n0);
    if (n0 == std::string::npos || n1 == std::string::npos) break;
    labels.push_back(xml.substr(n0 + 6, n1 - n0 - 6));
    pos = n1;
  }
  return labels;
}

std::vector<uint8_t> encodeQtmPacket(QtmPacketType type, const std::vector<uint8_t>& payload) {
  std::vector<uint8_t> b;
  put32(b, static_cast<uint32_t>(8 + payload.size()));
  put32(b, static_cast<uint32_t>(type));
  b.insert(b.end(), payload.begin(), payload.end());
  return b;
}

std::vector<uint8_t> encodeQtmString(QtmPacketType type, const std::string& s) {
  std::vector<uint8_t> p(s.begin(), s.end());
  p.push_back(0);
  return encodeQtmPacket(type, p);
}

std::vector<uint8_t> encodeQtmData(const QtmFrame& f, bool extra_unknown_component) {
  std::vector<uint8_t> d;
  put32(d, uint32_t(f.timestamp_us));
  put32(d, uint32_t(f.timestamp_us >> 32));
  put32(d, f.frame_number);
  put32(d, extra_unknown_component ? 2 : 1);
  if (extra_unknown_component) {
    // A timecode component (type 17, 12-byte body) first: a client must skip it by its size.
    put32(d, 20);
    put32(d, 17);
    put32(d, 0);
    put32(d, 0x12345678);
    put32(d, 0);
  }
  const size_t start = d.size();
  put32(d, 0);  // size, set below
  put32(d, static_cast<uint32_t>(f.component));
  put32(d, static_cast<uint32_t>(f.markers.size()));
  d.push_back(0), d.push_back(0), d.push_back(0), d.push_back(0);  // drop rate, out-of-sync rate
  for (const QtmMarker& m : f.markers) {
    putFloat(d, m.x_mm);
    putFloat(d, m.y_mm);
    putFloat(d, m.z_mm);
    if (f.component == QtmComponent::k3dRes) putFloat(d, m.residual_mm);
    if (f.component == QtmComponent::k3dNoLabels) put32(d, m.id);
  }
  set32(d, start, static_cast<uint32_t>(d.size() - start));
  return encodeQtmPacket(QtmPacketType::kData, d);
}

std::string qtm3dParametersXml(const std::vector<std::string>& labels, double frequency_hz) {
  std::string x =
      "<QTM_Parameters_Ver_1.25>\n<The_3D>\n<AxisUpwards>+Z</AxisUpwards>\n<CalibrationTime></CalibrationTime>\n";
  x += "<Labels>" + std::to_string(labels.size()) + "</Labels>\n";
  for (const auto& l : labels) x += "<Label>\n<Name>" + l + "</Name>\n<RGBColor>16711680</RGBColor>\n</Label>\n";
  x += "</The_3D>\n<General><Frequency>" + std::to_string(static_cast<int>(std::lround(frequency_hz))) +
       "</Frequency></General>\n</QTM_Parameters_Ver_1.25>";
  return x;
}

}  // namespace mocart::drivers
