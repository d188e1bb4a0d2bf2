// LogReader (mocart-offline, mocart-loginfo, every tool that reads a log) on an arbitrary file: it must read, skip
// or report every byte without allocating more than the file holds (a log chunk's events: no more than its body).
#include "fuzz_input.hpp"
#include "mocart/logio.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mocart::fuzz::writeTemp(data, size, ".lcmlog");
  mocart::LogReader r(path);
  mocart::LogEvent ev;
  int64_t events = 0, bytes = 0, last_offset = -1;
  while (r.next(ev)) {
    ++events;
    FUZZ_CHECK(ev.offset >= last_offset);  // a chunk's events share its offset
    last_offset = ev.offset;
    bytes += 28 + static_cast<int64_t>(ev.channel.size() + ev.data.size());
    FUZZ_CHECK(ev.data.size() <= mocart::chunk::kMaxBodyBytes || ev.channel != mocart::kLogChunkChannel);
  }
  const auto& s = r.stats();
  FUZZ_CHECK(s.events == events);
  FUZZ_CHECK(s.chunked_events <= events && s.chunk_plain_bytes <= bytes);
  // The file's own events (plain ones, and the chunks as they are in the file) are within it.
  const int64_t in_file = bytes - s.chunk_plain_bytes + s.chunk_file_bytes;
  FUZZ_CHECK(s.skipped_bytes + in_file <= static_cast<int64_t>(size));
  FUZZ_CHECK(!s.truncated || (s.truncated_at >= 0 && s.truncated_at < static_cast<int64_t>(size)));
  (void)r.damageReport();
  return 0;
}
