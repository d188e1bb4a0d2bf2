// What the log tests share: a new temporary file, a file's bytes in and out, and the plain LCM log format
// (LogWriter without chunks) for the tests about that format's own properties (offsets, truncation, resync).
#pragma once

#include "mocart/logio.hpp"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace mocart::test {
inline LogWriter::Options plain(size_t buffer_bytes = 1 << 20, bool background = false) {
  LogWriter::Options o;
  o.buffer_bytes = buffer_bytes;
  o.background = background;
  o.chunks = false;
  return o;
}
/// A new empty file /tmp/mocart_<tag>_XXXXXX (the caller removes it).
inline std::string tempLogPath(const char* tag) {
  std::string name = std::string("/tmp/mocart_") + tag + "_XXXXXX";
  close(mkstemp(name.data()));
  return name;
}
inline std::vector<char> slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
inline void spit(const std::string& p, const std::vector<char>& b) {
  std::ofstream(p, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
}
}  // namespace mocart::test
