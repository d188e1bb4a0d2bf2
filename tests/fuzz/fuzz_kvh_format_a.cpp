// KVH Format A parser on arbitrary bytes, fed in chunks of a size picked by the first byte. Every frame it accepts
// must re-encode to a frame that parses to the same fields.
#include "fuzz_input.hpp"
#include "kvh_format_a.hpp"

using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  KvhFormatAParser p;
  const std::vector<KvhAFrame> out = mocart::fuzz::feedInChunks<KvhFormatAParser, KvhAFrame>(p, data, size);
  FUZZ_CHECK(out.size() <= (size - 1) / KvhFormatAParser::kFrameSize);
  FUZZ_CHECK(p.counters().frames == static_cast<int64_t>(out.size()));
  FUZZ_CHECK(p.counters().crc_errors >= 0 && p.counters().skipped_bytes >= 0 && p.counters().seq_gaps >= 0);
  for (const KvhAFrame& f : out) {
    const auto e = encodeKvhA(f);
    KvhFormatAParser q;
    std::vector<KvhAFrame> again;
    q.feed(e.data(), e.size(), again);
    FUZZ_CHECK(again.size() == 1);
    FUZZ_CHECK(std::memcmp(again[0].gyro.data(), f.gyro.data(), sizeof f.gyro) == 0);
    FUZZ_CHECK(again[0].status == f.status && again[0].seq == f.seq && again[0].temperature_c == f.temperature_c);
  }
  return 0;
}
