// The plain LCM log format (LogWriter without chunks): for the tests about that format's own properties
// (offsets, truncation, resync, a write's bytes).
#pragma once

#include "mocart/logio.hpp"

namespace mocart::test {
inline LogWriter::Options plain(size_t buffer_bytes = 1 << 20, bool background = false) {
  LogWriter::Options o;
  o.buffer_bytes = buffer_bytes;
  o.background = background;
  o.chunks = false;
  return o;
}
}  // namespace mocart::test
