// mocart-loginfo: what a log holds: channels, counts, rates, time span, LCM type fingerprints, damage.
// Channels that are not mocart's are listed, counted and otherwise skipped.
#include "mocart/channels.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include <mocart/cart_pose_t.hpp>
#include <mocart/encoders_t.hpp>
#include <mocart/ground_truth_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/markers_world_t.hpp>
#include <mocart/mocap_frame_t.hpp>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cinttypes>
#include <cstdio>
#include <map>
#include <set>

int main(int argc, char** argv) {
  CLI::App app{"mocart-loginfo: summary of an LCM event log"};
  std::string log;
  app.add_option("log", log, "LCM log")->required()->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-loginfo");
  try {
    mocart::LogReader r(log);
    struct Ch {
      int64_t n = 0, bytes = 0, first = 0, last = 0;
      std::set<uint64_t> fingerprints;
      int64_t last_seq = -1, seq_gaps = 0, seq_back = 0;
    };
    // Types whose encoding starts with (fingerprint, utime, seq): their sequence numbers show losses.
    const std::set<uint64_t> with_seq{
        static_cast<uint64_t>(mocart::encoders_t::getHash()), static_cast<uint64_t>(mocart::gyro_t::getHash()),
        static_cast<uint64_t>(mocart::mocap_frame_t::getHash()), static_cast<uint64_t>(mocart::cart_pose_t::getHash()),
        static_cast<uint64_t>(mocart::markers_world_t::getHash()),
        static_cast<uint64_t>(mocart::ground_truth_t::getHash())};
    auto be64 = [](const uint8_t* p) {
      uint64_t v = 0;
      for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
      return v;
    };
    std::map<std::string, Ch> chs;
    mocart::LogEvent ev;
    int64_t first = INT64_MAX, last = INT64_MIN;
    while (r.next(ev)) {
      Ch& c = chs[ev.channel];
      if (c.n++ == 0) c.first = ev.timestamp_us;
      c.last = ev.timestamp_us;
      c.bytes += static_cast<int64_t>(ev.data.size());
      if (ev.data.size() >= 8) {
        const uint64_t fp = be64(ev.data.data());
        if (c.fingerprints.size() < 4) c.fingerprints.insert(fp);
        if (ev.data.size() >= 24 && with_seq.count(fp)) {
          const auto seq = static_cast<int64_t>(be64(ev.data.data() + 16));
          if (c.last_seq >= 0 && seq > c.last_seq + 1) c.seq_gaps += seq - c.last_seq - 1;
          if (c.last_seq >= 0 && seq <= c.last_seq) ++c.seq_back;
          c.last_seq = seq;
        }
      }
      first = std::min(first, ev.timestamp_us);
      last = std::max(last, ev.timestamp_us);
    }
    const double span = chs.empty() ? 0.0 : static_cast<double>(last - first) * 1e-6;
    std::printf("%s: %" PRId64 " events, %" PRId64 " bytes, %.1f s\n", log.c_str(), r.stats().events, r.stats().bytes, span);
    std::printf("%-22s %9s %9s %10s %9s  %-18s %s\n", "channel", "events", "rate Hz", "bytes", "seq gaps", "fingerprint", "");
    int64_t unknown = 0, gaps = 0;
    for (const auto& [name, c] : chs) {
      const double s = static_cast<double>(c.last - c.first) * 1e-6;
      const bool ours = mocart::channels::isSensorChannel(name.c_str()) ||
                        mocart::channels::isEstimatorChannel(name.c_str()) || name == mocart::channels::kGroundTruth ||
                        name == mocart::channels::kSessionInfo || name == mocart::channels::kStatus;
      if (!ours) unknown += c.n;
      gaps += c.seq_gaps;
      std::printf("%-22s %9" PRId64 " %9.1f %10" PRId64 " %9s  %016" PRIx64 "   %s\n", name.c_str(), c.n,
                  s > 0 ? static_cast<double>(c.n - 1) / s : 0.0, c.bytes,
                  c.last_seq >= 0 ? std::to_string(c.seq_gaps).c_str() : "-",
                  c.fingerprints.empty() ? 0 : *c.fingerprints.begin(), ours ? "" : "(not a mocart channel: skipped)");
    }
    std::printf("unknown-channel events: %" PRId64 "\n", unknown);
    std::printf("seq gaps (messages lost before the log): %" PRId64 "\n", gaps);
    if (!r.damageReport().empty()) std::printf("DAMAGE: %s\n", r.damageReport().c_str());
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
