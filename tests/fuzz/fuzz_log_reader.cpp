// LogReader (mocart-offline, mocart-loginfo, every tool that reads a log) on an arbitrary file: it must read, skip
// or report every byte without allocating more than the file holds (a log chunk's events: no more than its body);
// read again with a channel filter (LogReader::Options::channels), it gives exactly the wanted events of the first
// read, in order, and counts the same chunks.
#include "fuzz_input.hpp"
#include "mocart/logio.hpp"

#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mocart::fuzz::writeTemp(data, size, ".lcmlog");
  mocart::LogReader r(path);
  mocart::LogEvent ev;
  int64_t events = 0, bytes = 0, last_offset = -1;
  const auto want = [](std::string_view ch) { return !ch.empty() && (ch[0] & 1); };
  std::vector<mocart::LogEvent> wanted;
  while (r.next(ev)) {
    ++events;
    if (want(ev.channel)) wanted.push_back(ev);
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
  mocart::LogReader::Options only;
  only.channels = want;
  mocart::LogReader f(path, only);
  size_t k = 0;
  while (f.next(ev)) {
    FUZZ_CHECK(k < wanted.size());
    const mocart::LogEvent& w = wanted[k++];
    FUZZ_CHECK(ev.channel == w.channel && ev.data == w.data && ev.timestamp_us == w.timestamp_us &&
               ev.event_number == w.event_number && ev.offset == w.offset);
  }
  FUZZ_CHECK(k == wanted.size());
  FUZZ_CHECK(f.stats().events == static_cast<int64_t>(k) && f.stats().chunks == s.chunks &&
             f.stats().chunked_events == s.chunked_events && f.stats().bad_chunks == s.bad_chunks);
  return 0;
}
