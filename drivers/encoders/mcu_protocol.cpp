#include "mcu_protocol.hpp"

#include "mocart/core/bytes.hpp"
#include "mocart/drivers/crc.hpp"

namespace mocart::drivers {

void McuParser::feed(const uint8_t* data, size_t n, std::vector<McuCounts>& out) {
  buf_.insert(buf_.end(), data, data + n);
  size_t pos = 0;
  while (buf_.size() - pos >= 4) {
    const uint8_t* f = &buf_[pos];
    if (f[0] != kSync0 || f[1] != kSync1 || f[3] > kMaxPayload) {
      ++pos;
      ++c_.skipped_bytes;
      continue;
    }
    const size_t total = 4 + f[3] + 2;
    if (buf_.size() - pos < total) break;
    const uint16_t crc = le16(f + total - 2);
    if (crc16CcittFalse(f + 2, total - 4) != crc) {
      ++c_.crc_errors;
      ++pos;
      continue;
    }
    if (f[2] == kTypeCounts && f[3] == kCountsLen) {
      McuCounts c;
      c.seq = le32(f + 4);
      c.device_time_us = le32(f + 8);
      c.left = static_cast<int32_t>(le32(f + 12));
      c.right = static_cast<int32_t>(le32(f + 16));
      c.flags = f[20];
      c.bytes_after = buf_.size() - pos - total;
      out.push_back(c);
      ++c_.frames;
    } else {
      ++c_.unknown_types;
    }
    pos += total;
  }
  buf_.erase(buf_.begin(), buf_.begin() + static_cast<long>(pos));
}

std::array<uint8_t, 23> encodeMcuCounts(const McuCounts& c) {
  std::array<uint8_t, 23> b{};
  b[0] = McuParser::kSync0;
  b[1] = McuParser::kSync1;
  b[2] = McuParser::kTypeCounts;
  b[3] = McuParser::kCountsLen;
  putLe32(&b[4], c.seq);
  putLe32(&b[8], c.device_time_us);
  putLe32(&b[12], static_cast<uint32_t>(c.left));
  putLe32(&b[16], static_cast<uint32_t>(c.right));
  b[20] = c.flags;
  putLe16(&b[21], crc16CcittFalse(&b[2], 19));
  return b;
}

}  // namespace mocart::drivers
