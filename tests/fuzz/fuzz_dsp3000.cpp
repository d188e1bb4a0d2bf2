// KVH DSP-3000 ASCII parser on arbitrary bytes in chunks: every accepted line has a finite value, at most one line
// per line end.
#include "dsp3000.hpp"
#include "fuzz_input.hpp"

#include <algorithm>
#include <cmath>

using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  Dsp3000Parser p;
  std::vector<Dsp3000Line> out;
  mocart::fuzz::chunked(data + 1, size - 1, data[0] % 32, [&](const uint8_t* b, size_t n) {
    const size_t before = out.size();
    p.feed(b, n, out);
    for (size_t i = before; i < out.size(); ++i) FUZZ_CHECK(out[i].bytes_after < n);
  });
  const auto ends = static_cast<size_t>(std::count(data + 1, data + size, '\n'));
  FUZZ_CHECK(out.size() <= ends);
  for (const auto& l : out) FUZZ_CHECK(std::isfinite(l.value));
  FUZZ_CHECK(p.counters().lines == static_cast<int64_t>(out.size()));
  FUZZ_CHECK(p.counters().lines + p.counters().bad_lines <= static_cast<int64_t>(ends));
  return 0;
}
