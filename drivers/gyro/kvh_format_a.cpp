#include "kvh_format_a.hpp"

#include "mocart/core/bytes.hpp"
#include "mocart/drivers/crc.hpp"

namespace mocart::drivers {

void KvhFormatAParser::feed(const uint8_t* data, size_t n, std::vector<KvhAFrame>& out) {
  buf_.insert(buf_.end(), data, data + n);
  size_t pos = 0;
  while (buf_.size() - pos >= 4) {
    if (be32(&buf_[pos]) != kHeader) {
      ++pos;
      ++wire_bytes_;
      ++c_.skipped_bytes;
      continue;
    }
    if (buf_.size() - pos < kFrameSize) break;  // wait for the rest
    const uint8_t* f = &buf_[pos];
    if (crc32Mpeg2(f, 32) != be32(f + 32)) {
      ++c_.crc_errors;
      ++pos;  // slide one byte: a real frame may start inside this one
      ++wire_bytes_;
      continue;
    }
    KvhAFrame fr;
    for (int i = 0; i < 3; ++i) {
      fr.gyro[i] = beFloat(f + 4 + 4 * i);
      fr.accel[i] = beFloat(f + 16 + 4 * i);
    }
    fr.status = f[28];
    fr.seq = f[29];
    fr.temperature_c = static_cast<int16_t>(be16(f + 30));
    pos += kFrameSize;
    fr.bytes_after = buf_.size() - pos;
    fr.wire_bytes = wire_bytes_ + kFrameSize;
    wire_bytes_ = 0;
    if (last_seq_ >= 0) c_.seq_gaps += (fr.seq - ((last_seq_ + 1) & 127) + 128) & 127;
    last_seq_ = fr.seq;
    ++c_.frames;
    out.push_back(fr);
  }
  buf_.erase(buf_.begin(), buf_.begin() + static_cast<long>(pos));
}

std::array<uint8_t, 36> encodeKvhA(const KvhAFrame& fr) {
  std::array<uint8_t, 36> b{};
  putBe32(b.data(), KvhFormatAParser::kHeader);
  for (int i = 0; i < 3; ++i) {
    putBeFloat(b.data() + 4 + 4 * i, fr.gyro[i]);
    putBeFloat(b.data() + 16 + 4 * i, fr.accel[i]);
  }
  b[28] = fr.status;
  b[29] = fr.seq;
  putBe16(b.data() + 30, static_cast<uint16_t>(fr.temperature_c));
  putBe32(b.data() + 32, crc32Mpeg2(b.data(), 32));
  return b;
}

}  // namespace mocart::drivers
