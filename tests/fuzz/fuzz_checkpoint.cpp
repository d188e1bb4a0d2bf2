// The estimator's checkpoint (core/checkpoint.hpp) on arbitrary bytes: a file in the state folder that a crash, a
// full disk or another program may have damaged. It decodes or says why not; a decoded one re-encodes to the same
// bytes, and resuming a fresh estimator from it, then feeding it a few inputs, neither crashes nor throws.
// A first byte 0 wraps the rest in a valid envelope (magic, version, length, CRC-32), so that the fuzzer reaches the
// payload's parser without having to forge checksums; any other first byte leaves the bytes as they are.
#include "fuzz_input.hpp"
#include "mocart/core/checkpoint.hpp"
#include "mocart/core/estimator.hpp"

#include <cstdint>
#include <cstring>
#include <vector>

using namespace mocart;

namespace {
void le(std::vector<uint8_t>& b, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
// i + k without overflowing (a checkpoint's numbers can be anything).
int64_t plus(int64_t i, int64_t k) { return i > INT64_MAX - k ? 0 : i + k; }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* raw, size_t raw_size) {
  std::vector<uint8_t> b;
  if (raw_size >= 1 && raw[0] == 0) {
    b = {'M', 'C', 'K', 'P'};
    le(b, kCheckpointVersion, 4);
    le(b, raw_size - 1, 8);
    b.insert(b.end(), raw + 1, raw + raw_size);
    le(b, crc32(b.data(), b.size()), 4);
  } else {
    b.assign(raw, raw + raw_size);
  }
  const uint8_t* data = b.data();
  const size_t size = b.size();
  const DecodedCheckpoint d = decodeCheckpoint(data, size);
  if (!d.checkpoint) {
    FUZZ_CHECK(!d.error.empty());
    return 0;
  }
  const std::vector<uint8_t> again = encodeCheckpoint(*d.checkpoint);
  FUZZ_CHECK(again.size() == size && std::memcmp(again.data(), data, size) == 0);
  Estimator est{EstimatorConfig{}};
  if (!est.resume(d.checkpoint->estimator)) return 0;  // a state that does not fit: refused, the estimator fresh
  const EstimatorState& st = d.checkpoint->estimator;
  for (int i = 1; i <= 20; ++i) {
    const int64_t t = plus(st.newest_us, 10000 * i);
    EncoderSample e;
    e.time_us = t, e.seq = plus(st.last_seq[static_cast<int>(Stream::kEncoders)], i);
    e.left_count = e.right_count = i * 10;
    GyroSample g;
    g.time_us = t, g.seq = plus(st.last_seq[static_cast<int>(Stream::kGyro)], i);
    g.delta_angle_rad = 0.001, g.dt_s = 0.01;
    est.push(g);
    est.push(e);
  }
  est.flush();
  return 0;
}
