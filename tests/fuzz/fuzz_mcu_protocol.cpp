// mocart encoder board protocol parser on arbitrary bytes in chunks; accepted frames re-encode to themselves.
#include "fuzz_input.hpp"
#include "mcu_protocol.hpp"

using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  McuParser p;
  const std::vector<McuCounts> out = mocart::fuzz::feedInChunks<McuParser, McuCounts>(p, data, size);
  FUZZ_CHECK(out.size() <= (size - 1) / 23);
  FUZZ_CHECK(p.counters().frames == static_cast<int64_t>(out.size()));
  for (const McuCounts& c : out) {
    const auto e = encodeMcuCounts(c);
    McuParser q;
    std::vector<McuCounts> again;
    q.feed(e.data(), e.size(), again);
    FUZZ_CHECK(again.size() == 1);
    FUZZ_CHECK(again[0].seq == c.seq && again[0].device_time_us == c.device_time_us && again[0].left == c.left &&
               again[0].right == c.right && again[0].flags == c.flags);
  }
  return 0;
}
