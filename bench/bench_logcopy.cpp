// mocart-bench-logcopy: the offline benchmark's I/O floor through mocart's own log code (bench/offline.sh): reads
// every event of IN with LogReader and writes it unchanged with LogWriter to OUT, nothing else (no decode).
//   mocart-bench-logcopy IN OUT       prints "events N bytes B seconds S first_us T0 last_us T1"
//   mocart-bench-logcopy --read IN    the same, reading only (LogReader alone: the floor of every tool's read)
// S is the time of the loop (the writer closed); T0, T1 the first and last event's timestamp (the session's span).
// A log written by LogWriter (mocart-offline's output) is copied byte for byte: the event numbers it writes are
// 0, 1, ... again.
#include "mocart/cli.hpp"
#include "mocart/config.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include <CLI/CLI.hpp>

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <optional>

int main(int argc, char** argv) {
  CLI::App app{"mocart-bench-logcopy: every event of a log through LogReader and LogWriter, unchanged"};
  std::string in, out;
  bool read_only = false;
  app.add_option("input", in, "input LCM log")->required();
  app.add_option("output", out, "output LCM log");
  app.add_flag("--read", read_only, "only read (no output)");
  MOCART_PARSE(app, argc, argv);
  return mocart::guardedMain([&] {
    if (!read_only && out.empty()) throw mocart::ConfigError("command line", "output", "required (or --read)");
    const auto t0 = std::chrono::steady_clock::now();
    mocart::LogReader reader(in);
    std::optional<mocart::LogWriter> writer;
    if (!read_only) writer.emplace(out);
    mocart::LogEventView ev;  // as mocart-offline reads its input: from the reader's buffer
    int64_t first = 0, last = 0;
    while (reader.next(ev)) {
      if (reader.stats().events == 1) first = ev.timestamp_us;
      last = ev.timestamp_us;
      if (writer) writer->write(ev.timestamp_us, ev.channel, ev.data, ev.size);
    }
    if (writer) writer->close();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("events %" PRId64 " bytes %" PRId64 " seconds %.4f first_us %" PRId64 " last_us %" PRId64 "\n",
                reader.stats().events, writer ? writer->fileBytes() : reader.stats().bytes, s, first, last);
    if (const std::string d = reader.damageReport(); !d.empty()) std::fprintf(stderr, "input damaged: %s\n", d.c_str());
    return mocart::kExitOk;
  });
}
