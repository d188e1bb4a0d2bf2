#include "mocart/tools/loginfo.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/seq.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <utility>

namespace mocart::tools::loginfo {
namespace {

__attribute__((format(printf, 2, 3))) void appendf(std::string& out, const char* fmt, ...) {
  char b[2048];
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vsnprintf(b, sizeof(b), fmt, ap);
  va_end(ap);
  if (n < 0) return;
  if (static_cast<size_t>(n) < sizeof(b)) {
    out += b;
    return;
  }
  std::string big(static_cast<size_t>(n) + 1, '\0');
  va_start(ap, fmt);
  std::vsnprintf(big.data(), big.size(), fmt, ap);
  va_end(ap);
  big.pop_back();
  out += big;
}

std::string utc(int64_t us) {
  const time_t t = static_cast<time_t>(us / 1000000);
  tm g{};
  gmtime_r(&t, &g);
  char b[64];
  std::snprintf(b, sizeof(b), "%04d-%02d-%02d %02d:%02d:%02d.%03d UTC", g.tm_year + 1900, g.tm_mon + 1, g.tm_mday,
                g.tm_hour, g.tm_min, g.tm_sec, static_cast<int>((us / 1000) % 1000));
  return b;
}

std::string counters(const recorder_status_t& s) {
  std::string r;
  appendf(r,
          "received %" PRId64 ", written %" PRId64 ", cap drops %" PRId64 ", unwritten %" PRId64
          ", write errors %" PRId64 ", kernel drops %" PRId64 ", queued %" PRId64
          " B (max %.1f of %.0f MiB), receive buffer %" PRId64 " B, longest write/sync %.3f s",
          s.received, s.written, s.cap_drops, s.unwritten, s.write_errors, s.kernel_drops, s.queued_bytes,
          static_cast<double>(s.max_queued_bytes) / 1048576.0, static_cast<double>(s.queue_cap_bytes) / 1048576.0,
          s.recv_buf_bytes, static_cast<double>(s.max_write_latency_us) * 1e-6);
  if (!s.last_error.empty()) r += "; last error: " + s.last_error;
  return r;
}

void addFingerprints(Channel& a, const Channel& c) {
  for (auto fp : c.fingerprints) {
    if (a.fingerprints.size() < 4) a.fingerprints.insert(fp);
  }
}

/// The next file of one recording continues the channel: a gap in the numbering between the files is a loss too.
void appendFile(Channel& a, const Channel& c) {
  a.events += c.events;
  a.bytes += c.bytes;
  a.last_us = c.last_us;
  addFingerprints(a, c);
  if (c.first_seq < 0) return;
  if (a.last_seq >= 0 && c.first_seq > a.last_seq + 1) a.seq_gaps += c.first_seq - a.last_seq - 1;
  if (a.last_seq >= 0 && c.first_seq <= a.last_seq) ++a.seq_back;
  if (a.first_seq < 0) {
    a.first_seq = c.first_seq;
    a.first_seq_us = c.first_seq_us;
  }
  a.seq_gaps += c.seq_gaps;
  a.seq_back += c.seq_back;
  a.last_seq = c.last_seq;
  a.last_seq_us = c.last_seq_us;
}

/// Another recording's channel: its gaps add up, the gap between recordings is not counted here (Between).
void addRecording(Channel& a, const Channel& c) {
  a.events += c.events;
  a.bytes += c.bytes;
  a.first_us = std::min(a.first_us, c.first_us);
  a.last_us = std::max(a.last_us, c.last_us);
  addFingerprints(a, c);
  if (c.first_seq < 0) return;
  a.seq_gaps += c.seq_gaps;
  if (a.last_seq < 0) a.last_seq = c.last_seq;
}

/// Channels of from into into: a new channel is copied, a known one combined with add.
void merge(std::map<std::string, Channel>& into, const std::map<std::string, Channel>& from,
           void (*add)(Channel&, const Channel&)) {
  for (const auto& [name, c] : from) {
    auto it = into.find(name);
    if (it == into.end()) {
      into[name] = c;
    } else {
      add(it->second, c);
    }
  }
}

void countEvent(Channel& c, const LogEvent& ev) {
  if (c.events++ == 0) c.first_us = ev.timestamp_us;
  c.last_us = ev.timestamp_us;
  c.bytes += static_cast<int64_t>(ev.data.size());
  if (const uint64_t fp = messageFingerprint(ev.data.data(), ev.data.size()); fp && c.fingerprints.size() < 4)
    c.fingerprints.insert(fp);
  const int64_t seq = messageSeq(ev.data.data(), ev.data.size());
  if (seq < 0) return;
  if (c.last_seq >= 0 && seq > c.last_seq + 1) c.seq_gaps += seq - c.last_seq - 1;
  if (c.last_seq >= 0 && seq <= c.last_seq) ++c.seq_back;
  if (c.first_seq < 0) {
    c.first_seq = seq;
    c.first_seq_us = ev.timestamp_us;
  }
  c.last_seq = seq;
  c.last_seq_us = ev.timestamp_us;
}

/// The recorder's own events, through the wire check (mocart::decode): a damaged or hostile event is never trusted.
void readOwn(File& f, const LogEvent& ev) {
  if (ev.channel == channels::kLogMetadata) {
    if (f.has_meta) return;
    if (auto m = decode<log_metadata_t>(ev.data.data(), ev.data.size())) {
      f.meta = *m;
      f.has_meta = true;
      ++f.own;
    }
    return;
  }
  const bool summary = ev.channel == channels::kRecorderSummary;
  if (!summary && ev.channel != channels::kRecorderStatus) return;
  auto m = decode<recorder_status_t>(ev.data.data(), ev.data.size());
  if (!m || !f.has_meta || m->session_id != f.meta.session_id) return;
  ++f.own;
  (summary ? f.summary : f.status) = *m;
  (summary ? f.has_summary : f.has_status) = true;
}

std::vector<Recording> groupRecordings(const std::vector<File>& files) {
  std::vector<Recording> recs;
  for (size_t i = 0; i < files.size(); ++i) {
    const File& f = files[i];
    if (!recs.empty() && f.has_meta && files[recs.back().files.back()].has_meta &&
        files[recs.back().files.back()].meta.session_id == f.meta.session_id) {
      recs.back().files.push_back(i);
    } else {
      recs.push_back({});
      recs.back().files.push_back(i);
    }
  }
  for (Recording& rec : recs) {
    const File& f0 = files[rec.files.front()];
    if (f0.has_meta) {
      for (size_t i = 0; i < rec.files.size(); ++i) {
        const int expected = f0.meta.file_index + static_cast<int>(i);
        if (files[rec.files[i]].meta.file_index != expected) {
          rec.missing_file_index = expected;
          break;
        }
      }
    }
    for (size_t i : rec.files) {
      const File& f = files[i];
      rec.bus_events += f.events - f.own;
      rec.own_events += f.own;
      merge(rec.channels, f.channels, appendFile);
    }
  }
  return recs;
}

Between lossesBetween(const std::vector<Recording>& recs, size_t k) {
  Between b;
  b.before = k;
  b.after = k + 1;
  for (const auto& [name, cb] : recs[k + 1].channels) {
    const auto it = recs[k].channels.find(name);
    if (it == recs[k].channels.end() || it->second.last_seq < 0 || cb.first_seq < 0) continue;
    const Channel& ca = it->second;
    Loss l;
    l.channel = name;
    l.from_seq = ca.last_seq + 1;
    l.to_seq = cb.first_seq - 1;
    l.from_us = ca.last_seq_us;
    l.to_us = cb.first_seq_us;
    l.restarted = cb.first_seq <= ca.last_seq;
    l.lost = l.restarted ? 0 : cb.first_seq - ca.last_seq - 1;
    if (l.restarted || l.lost > 0) b.losses.push_back(l);
  }
  return b;
}

}  // namespace

File readFile(const std::string& path) {
  File f;
  f.path = path;
  LogReader r(path);
  LogEvent ev;
  while (r.next(ev)) {
    readOwn(f, ev);
    countEvent(f.channels[ev.channel], ev);
    f.first_us = std::min(f.first_us, ev.timestamp_us);
    f.last_us = std::max(f.last_us, ev.timestamp_us);
  }
  f.events = r.stats().events;
  f.bytes = r.stats().bytes;
  f.damage = r.damageReport();
  return f;
}

Report summarize(const std::vector<std::string>& paths) {
  Report r;
  for (const auto& p : paths) r.files.push_back(readFile(p));
  // Recording order: mocart-record's session start and file index; other logs by their first event.
  auto key = [](const File& f) {
    return std::make_pair(f.has_meta ? f.meta.session_start_utime : f.first_us, f.has_meta ? f.meta.file_index : 0);
  };
  std::stable_sort(r.files.begin(), r.files.end(), [&](const File& a, const File& b) { return key(a) < key(b); });
  for (const File& f : r.files) {
    r.events += f.events;
    r.bytes += f.bytes;
    if (f.events) {
      r.first_us = std::min(r.first_us, f.first_us);
      r.last_us = std::max(r.last_us, f.last_us);
    }
  }
  r.recordings = groupRecordings(r.files);
  for (const Recording& rec : r.recordings) {
    merge(r.channels, rec.channels, addRecording);
  }
  for (const auto& [name, c] : r.channels) {
    if (!channels::isMocart(name)) r.unknown_events += c.events;
    r.seq_gaps += c.seq_gaps;
  }
  for (size_t k = 0; k + 1 < r.recordings.size(); ++k) {
    r.between.push_back(lossesBetween(r.recordings, k));
    for (const Loss& l : r.between.back().losses) r.lost_between += l.lost;
  }
  return r;
}

namespace {

void renderRecording(std::string& o, const Report& r, size_t k) {
  const Recording& rec = r.recordings[k];
  const File& f0 = r.files[rec.files.front()];
  const File& fl = r.files[rec.files.back()];
  std::string names;
  for (size_t i : rec.files) names += (names.empty() ? "" : ", ") + r.files[i].path;
  if (!f0.has_meta) {
    appendf(o, "recording %zu: %s: no LOG_METADATA (not written by mocart-record)\n", k + 1, names.c_str());
  } else {
    const auto& m = f0.meta;
    appendf(o,
            "recording %zu: %s session %016" PRIx64 ", %zu file(s) (%s), started %s, %s@%s pid %d, mocart %s, LCM %s\n",
            k + 1, m.recorder.c_str(), static_cast<uint64_t>(m.session_id), rec.files.size(), names.c_str(),
            utc(m.session_start_utime).c_str(), m.user.c_str(), m.host.c_str(), m.pid, m.mocart_revision.c_str(),
            m.lcm_version.c_str());
    appendf(o, "  url %s, channels %s\n  command: %s\n", m.lcm_url.c_str(), m.channels.c_str(), m.command_line.c_str());
    if (rec.missing_file_index >= 0)
      appendf(o, "  MISSING FILE: file index %d of the recording is not among the logs given\n",
              rec.missing_file_index);
    if (m.file_index != 0) o += "  MISSING FILE: the recording's first file(s) are not among the logs given\n";
    appendf(o, "  events: %" PRId64 " bus messages, %" PRId64 " of the recorder's own\n", rec.bus_events,
            rec.own_events);
  }
  if (fl.has_status) appendf(o, "  last status %s: %s\n", utc(fl.status.utime).c_str(), counters(fl.status).c_str());
  const recorder_status_t* latest = fl.has_summary ? &fl.summary : fl.has_status ? &fl.status : nullptr;
  for (int i = 0; latest && i < latest->num_channels; ++i) {
    if (latest->channel_cap_drops[i] > 0 || latest->channel_seq_gaps[i] > 0) {
      appendf(o, "  on arrival at the recorder: %s received %" PRId64 ", cap drops %" PRId64 ", seq gaps %" PRId64 "\n",
              latest->channel[i].c_str(), latest->channel_received[i], latest->channel_cap_drops[i],
              latest->channel_seq_gaps[i]);
    }
  }
  if (fl.has_summary) {
    appendf(o, "  summary %s: %s\n", utc(fl.summary.utime).c_str(), counters(fl.summary).c_str());
    const int64_t before = f0.has_meta ? f0.meta.messages_before : 0;
    if (fl.summary.written == before + rec.bus_events) {
      appendf(o, "  check: the files hold the %" PRId64 " bus messages the recorder wrote\n", rec.bus_events);
    } else {
      appendf(o, "  MISMATCH: the files hold %" PRId64 " bus messages, the recorder wrote %" PRId64 "\n",
              rec.bus_events, fl.summary.written - before);
    }
  } else if (f0.has_meta) {
    o += "  no closing summary: the recorder did not stop cleanly\n";
  }
}

void renderBetween(std::string& o, const Report& r, const Between& b) {
  const File& a = r.files[r.recordings[b.before].files.back()];
  const File& n = r.files[r.recordings[b.after].files.front()];
  appendf(o, "between recordings %zu and %zu: %.3f s without events (%s ends %s, %s starts %s)\n", b.before + 1,
          b.after + 1, static_cast<double>(n.first_us - a.last_us) * 1e-6, a.path.c_str(), utc(a.last_us).c_str(),
          n.path.c_str(), utc(n.first_us).c_str());
  for (const Loss& l : b.losses) {
    if (l.restarted) {
      appendf(o, "  restarted %s: seq %" PRId64 " after %" PRId64 " (its publisher restarted: losses unknown)\n",
              l.channel.c_str(), l.to_seq + 1, l.from_seq - 1);
    } else {
      appendf(o, "  lost %s: %" PRId64 " messages (seq %" PRId64 "..%" PRId64 ") between %s and %s (%.3f s)\n",
              l.channel.c_str(), l.lost, l.from_seq, l.to_seq, utc(l.from_us).c_str(), utc(l.to_us).c_str(),
              static_cast<double>(l.to_us - l.from_us) * 1e-6);
    }
  }
}

}  // namespace

std::string render(const Report& r) {
  std::string o;
  for (const File& f : r.files) {
    const double span = f.events ? static_cast<double>(f.last_us - f.first_us) * 1e-6 : 0.0;
    appendf(o, "%s: %" PRId64 " events, %" PRId64 " bytes, %.1f s\n", f.path.c_str(), f.events, f.bytes, span);
  }
  if (r.files.size() > 1) {
    appendf(o, "together: %zu files, %zu recording(s), %" PRId64 " events, %" PRId64 " bytes, %.1f s\n", r.files.size(),
            r.recordings.size(), r.events, r.bytes,
            r.events ? static_cast<double>(r.last_us - r.first_us) * 1e-6 : 0.0);
  }
  for (size_t k = 0; k < r.recordings.size(); ++k) renderRecording(o, r, k);
  appendf(o, "%-22s %9s %9s %10s %9s  %-18s %s\n", "channel", "events", "rate Hz", "bytes", "seq gaps", "fingerprint",
          "");
  for (const auto& [name, c] : r.channels) {
    const double s = static_cast<double>(c.last_us - c.first_us) * 1e-6;
    appendf(o, "%-22s %9" PRId64 " %9.1f %10" PRId64 " %9s  %016" PRIx64 "   %s\n", name.c_str(), c.events,
            s > 0 ? static_cast<double>(c.events - 1) / s : 0.0, c.bytes,
            c.last_seq >= 0 ? std::to_string(c.seq_gaps).c_str() : "-",
            c.fingerprints.empty() ? 0 : *c.fingerprints.begin(),
            channels::isMocart(name) ? "" : "(not a mocart channel: skipped)");
  }
  appendf(o, "unknown-channel events: %" PRId64 "\n", r.unknown_events);
  appendf(o, "seq gaps (messages lost before the log): %" PRId64 "\n", r.seq_gaps);
  if (r.recordings.size() > 1) {
    for (const Between& b : r.between) renderBetween(o, r, b);
    appendf(o, "lost between recordings: %" PRId64 "\n", r.lost_between);
  }
  for (const File& f : r.files) {
    if (f.damage.empty()) continue;
    const bool many = r.files.size() > 1;
    appendf(o, "DAMAGE: %s%s%s\n", many ? f.path.c_str() : "", many ? ": " : "", f.damage.c_str());
  }
  return o;
}

}  // namespace mocart::tools::loginfo
