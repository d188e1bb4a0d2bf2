// mocart-bench-publisher: a paced LCM publisher for the recorder benchmark and tests, and the counter of what
// the recorders kept.
//   publish: mocart-bench-publisher --rate N --seconds S [--channel CH] [--min-bytes 40] [--max-bytes 4096]
//     publishes mocart.raw_bytes_t (it carries seq) on CH, seq 0, 1, ..., sizes log-uniform in [min, max] bytes
//     (encoded), paced at N msg/s; prints "published CH N in S s (R msg/s)".
//   count:   mocart-bench-publisher --count --channel CH --expect N LOG [LOG...]
//     prints "CH recorded R distinct D duplicates X lost L outside O first_us T0 last_us T1" (lost = N - D, from
//     the logs' sequence numbers; T0, T1 the first and last receive time).
#include "mocart/cli.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/seq.hpp"

#include <mocart/raw_bytes_t.hpp>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>
#include <vector>

int main(int argc, char** argv) {
  CLI::App app{"mocart-bench-publisher: paced publisher and loss counter for the recorder benchmark"};
  double rate = 1000, seconds = 5;
  int min_bytes = 40, max_bytes = 4096;
  std::string channel = "BENCH", url;
  bool count = false;
  int64_t expect = 0;
  std::vector<std::string> logs;
  app.add_option("--rate", rate, "messages per second");
  app.add_option("--seconds", seconds, "how long to publish");
  app.add_option("--channel", channel, "channel");
  app.add_option("--min-bytes", min_bytes, "smallest encoded message, bytes");
  app.add_option("--max-bytes", max_bytes, "largest encoded message, bytes");
  app.add_option("--lcm-url", url, "LCM URL");
  app.add_flag("--count", count, "count what the logs hold instead of publishing");
  app.add_option("--expect", expect, "with --count: messages published");
  app.add_option("logs", logs, "with --count: logs");
  MOCART_PARSE(app, argc, argv);
  if (count) {
    std::vector<uint8_t> seen(static_cast<size_t>(std::max<int64_t>(expect, 0)), 0);
    int64_t recorded = 0, distinct = 0, dup = 0, outside = 0, first_ts = 0, last_ts = 0;
    for (const auto& p : logs) {
      mocart::LogReader r(p);
      mocart::LogEvent ev;
      while (r.next(ev)) {
        if (ev.channel != channel) continue;
        if (recorded++ == 0) first_ts = ev.timestamp_us;
        last_ts = std::max(last_ts, ev.timestamp_us);
        const int64_t s = mocart::messageSeq(ev.data.data(), ev.data.size());
        if (s < 0 || s >= expect) {
          ++outside;
          continue;
        }
        if (seen[static_cast<size_t>(s)]++) {
          ++dup;
        } else {
          ++distinct;
        }
      }
    }
    std::printf("%s recorded %" PRId64 " distinct %" PRId64 " duplicates %" PRId64 " lost %" PRId64 " outside %" PRId64
                " first_us %" PRId64 " last_us %" PRId64 "\n",
                channel.c_str(), recorded, distinct, dup, expect - distinct, outside, first_ts, last_ts);
    return 0;
  }
  mocart::installStopHandler();
  auto bus = mocart::openBus(url);
  mocart::raw_bytes_t m;
  m.source = "bench";
  const int overhead = 8 + 8 + 8 + 4 + static_cast<int>(m.source.size()) + 1 + 4;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(std::log(min_bytes), std::log(max_bytes));
  const auto n = static_cast<int64_t>(rate * seconds);
  const auto t0 = std::chrono::steady_clock::now();
  int64_t i = 0, bytes = 0;
  for (; i < n && !mocart::stopRequested(); ++i) {
    const auto target = t0 + std::chrono::nanoseconds(static_cast<int64_t>(static_cast<double>(i) * 1e9 / rate));
    if (target - std::chrono::steady_clock::now() > std::chrono::microseconds(50))
      std::this_thread::sleep_until(target);
    const int size = static_cast<int>(std::lround(std::exp(u(rng))));
    m.num_bytes = std::max(0, size - overhead);
    m.data.assign(static_cast<size_t>(m.num_bytes), static_cast<uint8_t>(i));
    m.utime = mocart::nowUtime();
    m.seq = i;
    bus->publish(channel, &m);
    bytes += overhead + m.num_bytes;
  }
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("published %s %" PRId64 " in %.2f s (%.0f msg/s, %.1f MB/s)\n", channel.c_str(), i, el,
              static_cast<double>(i) / el, static_cast<double>(bytes) / el / 1e6);
  return 0;
}
