// mocart-loginfo LOG [LOG...]: what logs hold: channels, counts, rates, time span, LCM type fingerprints, damage,
// and, for logs written by mocart-record, the recording's metadata, its last status and its closing summary.
// Several logs are accounted for together: the files of one recording (split files) as one, and between two
// recordings (a recorder killed and restarted) the messages lost in the gap, per channel, from the sequence numbers.
// Channels that are not mocart's are listed, counted and otherwise skipped.
#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/seq.hpp"

#include <mocart/log_metadata_t.hpp>
#include <mocart/recorder_status_t.hpp>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <ctime>
#include <map>
#include <set>

namespace {

struct Ch {
  int64_t n = 0, bytes = 0, first = 0, last = 0;
  std::set<uint64_t> fingerprints;
  int64_t first_seq = -1, last_seq = -1, seq_gaps = 0, seq_back = 0;
  int64_t first_seq_ts = 0, last_seq_ts = 0;
};

struct FileInfo {
  std::string path;
  bool has_meta = false, has_status = false, has_summary = false;
  mocart::log_metadata_t meta;
  mocart::recorder_status_t status, summary;
  int64_t events = 0, bytes = 0, first = INT64_MAX, last = INT64_MIN, own = 0;
  std::string damage;
  std::map<std::string, Ch> chs;
};

std::string utc(int64_t us) {
  const time_t t = static_cast<time_t>(us / 1000000);
  tm g{};
  gmtime_r(&t, &g);
  char b[64];
  std::snprintf(b, sizeof(b), "%04d-%02d-%02d %02d:%02d:%02d.%03d UTC", g.tm_year + 1900, g.tm_mon + 1, g.tm_mday,
                g.tm_hour, g.tm_min, g.tm_sec, static_cast<int>((us / 1000) % 1000));
  return b;
}

std::string counters(const mocart::recorder_status_t& s) {
  char b[512];
  std::snprintf(b, sizeof(b),
                "received %" PRId64 ", written %" PRId64 ", cap drops %" PRId64 ", unwritten %" PRId64
                ", write errors %" PRId64 ", kernel drops %" PRId64 ", queued %" PRId64
                " B (max %.1f of %.0f MiB), "
                "receive buffer %" PRId64 " B, longest write/sync %.3f s",
                s.received, s.written, s.cap_drops, s.unwritten, s.write_errors, s.kernel_drops, s.queued_bytes,
                static_cast<double>(s.max_queued_bytes) / 1048576.0, static_cast<double>(s.queue_cap_bytes) / 1048576.0,
                s.recv_buf_bytes, static_cast<double>(s.max_write_latency_us) * 1e-6);
  std::string r = b;
  if (!s.last_error.empty()) r += "; last error: " + s.last_error;
  return r;
}

FileInfo readFile(const std::string& path) {
  FileInfo f;
  f.path = path;
  mocart::LogReader r(path);
  mocart::LogEvent ev;
  while (r.next(ev)) {
    const auto* d = ev.data.data();
    // Through the wire check (mocart::decode): a damaged or hostile event is skipped, never trusted.
    if (ev.channel == mocart::channels::kLogMetadata && !f.has_meta) {
      if (auto m = mocart::decode<mocart::log_metadata_t>(ev.data.data(), ev.data.size())) {
        f.meta = *m;
        f.has_meta = true;
        ++f.own;
      }
    } else if (ev.channel == mocart::channels::kRecorderStatus || ev.channel == mocart::channels::kRecorderSummary) {
      auto m = mocart::decode<mocart::recorder_status_t>(ev.data.data(), ev.data.size());
      if (m && f.has_meta && m->session_id == f.meta.session_id) {
        const mocart::recorder_status_t& s = *m;
        ++f.own;
        if (ev.channel == mocart::channels::kRecorderSummary) {
          f.summary = s;
          f.has_summary = true;
        } else {
          f.status = s;
          f.has_status = true;
        }
      }
    }
    Ch& c = f.chs[ev.channel];
    if (c.n++ == 0) c.first = ev.timestamp_us;
    c.last = ev.timestamp_us;
    c.bytes += static_cast<int64_t>(ev.data.size());
    if (ev.data.size() >= 8 && c.fingerprints.size() < 4) c.fingerprints.insert(mocart::readBe64(d));
    const int64_t seq = mocart::messageSeq(d, ev.data.size());
    if (seq >= 0) {
      if (c.last_seq >= 0 && seq > c.last_seq + 1) c.seq_gaps += seq - c.last_seq - 1;
      if (c.last_seq >= 0 && seq <= c.last_seq) ++c.seq_back;
      if (c.first_seq < 0) {
        c.first_seq = seq;
        c.first_seq_ts = ev.timestamp_us;
      }
      c.last_seq = seq;
      c.last_seq_ts = ev.timestamp_us;
    }
    f.first = std::min(f.first, ev.timestamp_us);
    f.last = std::max(f.last, ev.timestamp_us);
  }
  f.events = r.stats().events;
  f.bytes = r.stats().bytes;
  f.damage = r.damageReport();
  return f;
}

bool ours(const std::string& name) { return mocart::channels::isMocart(name); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocart-loginfo: summary of LCM event logs (several: the files of one or more recordings)"};
  std::vector<std::string> logs;
  app.add_option("logs", logs, "LCM logs (any order: mocart-record logs are ordered by their metadata)")
      ->required()
      ->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-loginfo");
  try {
    std::vector<FileInfo> files;
    for (const auto& p : logs) files.push_back(readFile(p));
    // Recording order: mocart-record's session start and file index; other logs by their first event.
    auto key = [](const FileInfo& f) {
      return std::make_pair(f.has_meta ? f.meta.session_start_utime : f.first, f.has_meta ? f.meta.file_index : 0);
    };
    std::stable_sort(files.begin(), files.end(), [&](const FileInfo& a, const FileInfo& b) { return key(a) < key(b); });
    // Recordings: consecutive files of one recorder session.
    std::vector<std::vector<const FileInfo*>> recs;
    for (const auto& f : files) {
      if (!recs.empty() && f.has_meta && recs.back().back()->has_meta &&
          recs.back().back()->meta.session_id == f.meta.session_id) {
        recs.back().push_back(&f);
      } else {
        recs.push_back({&f});
      }
    }

    int64_t all_events = 0, all_bytes = 0, first = INT64_MAX, last = INT64_MIN;
    for (const auto& f : files) {
      const double span = f.events ? static_cast<double>(f.last - f.first) * 1e-6 : 0.0;
      std::printf("%s: %" PRId64 " events, %" PRId64 " bytes, %.1f s\n", f.path.c_str(), f.events, f.bytes, span);
      all_events += f.events;
      all_bytes += f.bytes;
      if (f.events) {
        first = std::min(first, f.first);
        last = std::max(last, f.last);
      }
    }
    if (files.size() > 1) {
      std::printf("together: %zu files, %zu recording(s), %" PRId64 " events, %" PRId64 " bytes, %.1f s\n",
                  files.size(), recs.size(), all_events, all_bytes,
                  all_events ? static_cast<double>(last - first) * 1e-6 : 0.0);
    }

    // Per recording: metadata, last status, summary, and the recorder's count against the files.
    std::vector<std::map<std::string, Ch>> rec_chs(recs.size());
    int64_t within_gaps = 0;
    for (size_t k = 0; k < recs.size(); ++k) {
      const auto& rf = recs[k];
      const FileInfo& f0 = *rf.front();
      std::string names;
      for (const auto* f : rf) names += (names.empty() ? "" : ", ") + f->path;
      if (!f0.has_meta) {
        std::printf("recording %zu: %s: no LOG_METADATA (not written by mocart-record)\n", k + 1, names.c_str());
      } else {
        const auto& m = f0.meta;
        std::printf("recording %zu: %s session %016" PRIx64
                    ", %zu file(s) (%s), started %s, %s@%s pid %d, mocart %s, LCM %s\n",
                    k + 1, m.recorder.c_str(), static_cast<uint64_t>(m.session_id), rf.size(), names.c_str(),
                    utc(m.session_start_utime).c_str(), m.user.c_str(), m.host.c_str(), m.pid,
                    m.mocart_revision.c_str(), m.lcm_version.c_str());
        std::printf("  url %s, channels %s\n  command: %s\n", m.lcm_url.c_str(), m.channels.c_str(),
                    m.command_line.c_str());
        for (size_t i = 0; i < rf.size(); ++i) {
          if (rf[i]->meta.file_index != rf.front()->meta.file_index + static_cast<int>(i)) {
            std::printf("  MISSING FILE: file index %d of the recording is not among the logs given\n",
                        rf.front()->meta.file_index + static_cast<int>(i));
            break;
          }
        }
        if (f0.meta.file_index != 0)
          std::printf("  MISSING FILE: the recording's first file(s) are not among the logs given\n");
      }
      const FileInfo& fl = *rf.back();
      int64_t bus = 0;
      int64_t own = 0;
      for (const auto* f : rf) {
        bus += f->events - f->own;
        own += f->own;
      }
      if (f0.has_meta) std::printf("  events: %" PRId64 " bus messages, %" PRId64 " of the recorder's own\n", bus, own);
      if (fl.has_status)
        std::printf("  last status %s: %s\n", utc(fl.status.utime).c_str(), counters(fl.status).c_str());
      const mocart::recorder_status_t* latest = fl.has_summary ? &fl.summary : fl.has_status ? &fl.status : nullptr;
      if (latest) {
        for (int i = 0; i < latest->num_channels; ++i) {
          if (latest->channel_cap_drops[i] > 0 || latest->channel_seq_gaps[i] > 0) {
            std::printf("  on arrival at the recorder: %s received %" PRId64 ", cap drops %" PRId64
                        ", seq gaps %" PRId64 "\n",
                        latest->channel[i].c_str(), latest->channel_received[i], latest->channel_cap_drops[i],
                        latest->channel_seq_gaps[i]);
          }
        }
      }
      if (fl.has_summary) {
        std::printf("  summary %s: %s\n", utc(fl.summary.utime).c_str(), counters(fl.summary).c_str());
        const int64_t before = f0.has_meta ? f0.meta.messages_before : 0;
        if (fl.summary.written == before + bus) {
          std::printf("  check: the files hold the %" PRId64 " bus messages the recorder wrote\n", bus);
        } else {
          std::printf("  MISMATCH: the files hold %" PRId64 " bus messages, the recorder wrote %" PRId64 "\n", bus,
                      fl.summary.written - before);
        }
      } else if (f0.has_meta) {
        std::printf("  no closing summary: the recorder did not stop cleanly\n");
      }
      // Channels over the recording's files: a seq gap between two files of one recording is a loss too.
      auto& chs = rec_chs[k];
      for (const auto* f : rf) {
        for (const auto& [name, c] : f->chs) {
          auto it = chs.find(name);
          if (it == chs.end()) {
            chs[name] = c;
            continue;
          }
          Ch& a = it->second;
          a.n += c.n;
          a.bytes += c.bytes;
          a.last = c.last;
          for (auto fp : c.fingerprints) {
            if (a.fingerprints.size() < 4) a.fingerprints.insert(fp);
          }
          if (c.first_seq >= 0) {
            if (a.last_seq >= 0 && c.first_seq > a.last_seq + 1) a.seq_gaps += c.first_seq - a.last_seq - 1;
            if (a.last_seq >= 0 && c.first_seq <= a.last_seq) ++a.seq_back;
            if (a.first_seq < 0) {
              a.first_seq = c.first_seq;
              a.first_seq_ts = c.first_seq_ts;
            }
            a.seq_gaps += c.seq_gaps;
            a.seq_back += c.seq_back;
            a.last_seq = c.last_seq;
            a.last_seq_ts = c.last_seq_ts;
          }
        }
      }
    }

    // The channel table over everything.
    std::map<std::string, Ch> total;
    for (const auto& chs : rec_chs) {
      for (const auto& [name, c] : chs) {
        auto it = total.find(name);
        if (it == total.end()) {
          total[name] = c;
          continue;
        }
        Ch& a = it->second;
        a.n += c.n;
        a.bytes += c.bytes;
        a.first = std::min(a.first, c.first);
        a.last = std::max(a.last, c.last);
        for (auto fp : c.fingerprints) {
          if (a.fingerprints.size() < 4) a.fingerprints.insert(fp);
        }
        if (c.first_seq >= 0) {
          a.seq_gaps += c.seq_gaps;
          if (a.last_seq < 0) a.last_seq = c.last_seq;
        }
      }
    }
    std::printf("%-22s %9s %9s %10s %9s  %-18s %s\n", "channel", "events", "rate Hz", "bytes", "seq gaps",
                "fingerprint", "");
    int64_t unknown = 0;
    for (const auto& [name, c] : total) {
      const double s = static_cast<double>(c.last - c.first) * 1e-6;
      const bool mine = ours(name);
      if (!mine) unknown += c.n;
      within_gaps += c.seq_gaps;
      std::printf("%-22s %9" PRId64 " %9.1f %10" PRId64 " %9s  %016" PRIx64 "   %s\n", name.c_str(), c.n,
                  s > 0 ? static_cast<double>(c.n - 1) / s : 0.0, c.bytes,
                  c.last_seq >= 0 ? std::to_string(c.seq_gaps).c_str() : "-",
                  c.fingerprints.empty() ? 0 : *c.fingerprints.begin(), mine ? "" : "(not a mocart channel: skipped)");
    }
    std::printf("unknown-channel events: %" PRId64 "\n", unknown);
    std::printf("seq gaps (messages lost before the log): %" PRId64 "\n", within_gaps);

    // Between recordings: what the sequence numbers say was published while no recorder was writing.
    if (recs.size() > 1) {
      int64_t between = 0;
      for (size_t k = 0; k + 1 < recs.size(); ++k) {
        const FileInfo& a = *recs[k].back();
        const FileInfo& b = *recs[k + 1].front();
        std::printf("between recordings %zu and %zu: %.3f s without events (%s ends %s, %s starts %s)\n", k + 1, k + 2,
                    static_cast<double>(b.first - a.last) * 1e-6, a.path.c_str(), utc(a.last).c_str(), b.path.c_str(),
                    utc(b.first).c_str());
        for (const auto& [name, cb] : rec_chs[k + 1]) {
          const auto it = rec_chs[k].find(name);
          if (it == rec_chs[k].end() || it->second.last_seq < 0 || cb.first_seq < 0) continue;
          const Ch& ca = it->second;
          if (cb.first_seq <= ca.last_seq) {
            std::printf("  restarted %s: seq %" PRId64 " after %" PRId64 " (its publisher restarted: losses unknown)\n",
                        name.c_str(), cb.first_seq, ca.last_seq);
            continue;
          }
          const int64_t lost = cb.first_seq - ca.last_seq - 1;
          between += lost;
          if (lost > 0) {
            std::printf("  lost %s: %" PRId64 " messages (seq %" PRId64 "..%" PRId64 ") between %s and %s (%.3f s)\n",
                        name.c_str(), lost, ca.last_seq + 1, cb.first_seq - 1, utc(ca.last_seq_ts).c_str(),
                        utc(cb.first_seq_ts).c_str(), static_cast<double>(cb.first_seq_ts - ca.last_seq_ts) * 1e-6);
          }
        }
      }
      std::printf("lost between recordings: %" PRId64 "\n", between);
    }
    for (const auto& f : files) {
      if (!f.damage.empty()) {
        std::printf("DAMAGE: %s%s%s\n", files.size() > 1 ? f.path.c_str() : "", files.size() > 1 ? ": " : "",
                    f.damage.c_str());
      }
    }
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
