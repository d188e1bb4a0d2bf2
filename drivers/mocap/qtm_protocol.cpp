#include "qtm_protocol.hpp"

#include "mocart/core/bytes.hpp"

#include <cmath>

namespace mocart::drivers {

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
  appendLe32(b, static_cast<uint32_t>(8 + payload.size()));
  appendLe32(b, static_cast<uint32_t>(type));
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
  appendLe64(d, f.timestamp_us);
  appendLe32(d, f.frame_number);
  appendLe32(d, extra_unknown_component ? 2 : 1);
  if (extra_unknown_component) {
    // A timecode component (type 17, 12-byte body) first: a client must skip it by its size.
    appendLe32(d, 20);
    appendLe32(d, 17);
    appendLe32(d, 0);
    appendLe32(d, 0x12345678);
    appendLe32(d, 0);
  }
  const size_t start = d.size();
  appendLe32(d, 0);  // size, set below
  appendLe32(d, static_cast<uint32_t>(f.component));
  appendLe32(d, static_cast<uint32_t>(f.markers.size()));
  d.push_back(0), d.push_back(0), d.push_back(0), d.push_back(0);  // drop rate, out-of-sync rate
  for (const QtmMarker& m : f.markers) {
    appendLeFloat(d, m.x_mm);
    appendLeFloat(d, m.y_mm);
    appendLeFloat(d, m.z_mm);
    if (f.component == QtmComponent::k3dRes) appendLeFloat(d, m.residual_mm);
    if (f.component == QtmComponent::k3dNoLabels) appendLe32(d, m.id);
  }
  putLe32(&d[start], static_cast<uint32_t>(d.size() - start));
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
