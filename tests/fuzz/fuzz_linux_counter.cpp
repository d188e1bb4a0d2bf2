// Linux counter subsystem: struct counter_event records and the sysfs poller's lines, on arbitrary bytes in chunks.
#include "fuzz_input.hpp"
#include "linux_counter.hpp"

#include <algorithm>

using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const size_t chunk = data[0] % 64;
  CounterEventParser ev;
  std::vector<CounterEvent> events;
  mocart::fuzz::chunked(data + 1, size - 1, chunk, [&](const uint8_t* b, size_t n) { ev.feed(b, n, events); });
  FUZZ_CHECK(ev.events() == static_cast<int64_t>((size - 1) / CounterEventParser::kRecord));
  FUZZ_CHECK(ev.events() == static_cast<int64_t>(events.size()) + ev.errorEvents());
  for (const CounterEvent& e : events) {
    CounterEventParser q;
    std::vector<CounterEvent> again;
    const auto b = encodeCounterEvent(e);
    q.feed(b.data(), b.size(), again);
    FUZZ_CHECK(again.size() == 1 && again[0].value == e.value && again[0].timestamp_ns == e.timestamp_ns &&
               again[0].parent == e.parent);
  }
  SysfsLineParser s;
  std::vector<SysfsCounts> lines;
  mocart::fuzz::chunked(data + 1, size - 1, chunk, [&](const uint8_t* b, size_t n) { s.feed(b, n, lines); });
  const auto ends = static_cast<int64_t>(std::count(data + 1, data + size, '\n'));
  FUZZ_CHECK(static_cast<int64_t>(lines.size()) + s.badLines() == ends);
  return 0;
}
