#include "mocart/tools/loginfo.hpp"

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/safe_math.hpp"
#include "mocart/io/session_log.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/seq.hpp"
#include "mocart/wire.hpp"

#include <mocart/status_t.hpp>

#include <algorithm>
#include <cctype>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>
#include <tuple>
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

/// The chain's junk, gaps and new numberings of c added to a.
void addJudged(Channel& a, const Channel& c) {
  a.good = satAdd(a.good, c.good);
  if (c.good) {
    if (a.good == c.good || c.good_first_us < a.good_first_us) a.good_first_us = c.good_first_us;
    a.good_last_us = std::max(a.good_last_us, c.good_last_us);
  }
  a.seq_gaps = satAdd(a.seq_gaps, c.seq_gaps);
  a.seq_back = satAdd(a.seq_back, c.seq_back);
  a.seq_jumps = satAdd(a.seq_jumps, c.seq_jumps);
  a.time_jumps = satAdd(a.time_jumps, c.time_jumps);
  a.implausible.add(c.implausible);
  a.undecodable.add(c.undecodable);
}

/// The next file of one recording continues the channel: a gap in the numbering between the files is a loss too
/// (if the time between them allows it: io::classify), a numbering lower than the last one a seq going back.
void appendFile(Channel& a, const Channel& c) {
  a.events += c.events;
  a.bytes += c.bytes;
  a.last_us = c.last_us;
  addFingerprints(a, c);
  addJudged(a, c);
  if (c.first_seq < 0) return;
  if (a.last_seq >= 0) {
    const io::Link l = io::classify(io::ChainConfig{}, a.last_item, c.first_item);
    if (l == io::Link::kGap) a.seq_gaps = satAdd(a.seq_gaps, satSub(c.first_seq, a.last_seq) - 1);
    if (l == io::Link::kSeqBack) ++a.seq_back;
    if (l == io::Link::kSeqJump) ++a.seq_jumps;
    if (l == io::Link::kStamp) ++a.time_jumps;
  }
  if (a.first_seq < 0) {
    a.first_seq = c.first_seq;
    a.first_seq_us = c.first_seq_us;
    a.first_item = c.first_item;
  }
  a.last_seq = c.last_seq;
  a.last_seq_us = c.last_seq_us;
  a.last_item = c.last_item;
}

/// Another recording's channel: its gaps add up, the gap between recordings is not counted here (Between).
void addRecording(Channel& a, const Channel& c) {
  a.events += c.events;
  a.bytes += c.bytes;
  a.first_us = std::min(a.first_us, c.first_us);
  a.last_us = std::max(a.last_us, c.last_us);
  addFingerprints(a, c);
  addJudged(a, c);
  if (c.first_seq < 0) return;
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
}

/// What readFile keeps of a channel while it reads: its type's wire layout, and for a numbered channel its chain and
/// the receive times of the messages offered to it.
struct Track {
  int kind = 0;  // 0 not mocart's, 1 a mocart channel, 2 a STATUS channel
  const wire::Layout* layout = nullptr;
  uint64_t fingerprint = 0;
  std::unique_ptr<io::StreamChain> chain;  // numbered channels only
  std::vector<int64_t> recv;
};

Track trackOf(const std::string& channel) {
  Track t;
  const channels::Info* info = channels::find(channel);
  t.kind = channels::isStatusChannel(channel) ? 2 : info ? 1 : 0;
  if (!info) return t;
  const std::string type = info->type.substr(info->type.find('.') + 1);
  t.layout = wire::layoutByName(type);
  t.fingerprint = wire::fingerprintOf(type);
  if (info->numbered) t.chain = std::make_unique<io::StreamChain>(session_log::chainConfig(channel, false));
  return t;
}

/// One event: on a mocart channel the wire check of its type, then (numbered) the chain; on another channel the chain
/// if its messages are of a numbered mocart type (a benchmark's raw_bytes_t), nothing else. True if it decodes and
/// its time is the channel's now (a numbered channel's times wait for its chain's verdicts: settleChain).
bool judgeEvent(Track& t, Channel& c, const LogEvent& ev) {
  static const uint64_t layout_fp = wire::fingerprintOf("marker_layout_t");
  if ((t.layout && wire::check(*t.layout, t.fingerprint, ev.data.data(), ev.data.size())) ||
      (t.fingerprint == layout_fp && !compact::soundLayout(ev.data.data(), ev.data.size()))) {
    c.undecodable.add(ev.timestamp_us);
    return false;
  }
  // A foreign channel's message of a numbered type (its seq may be anything, negative included: junk, counted).
  const bool numbered = typeCarriesSeq(messageFingerprint(ev.data.data(), ev.data.size())) && ev.data.size() >= 24;
  if (!t.chain && t.kind == 0 && numbered) t.chain = std::make_unique<io::StreamChain>();
  if (!t.chain || !numbered) return t.kind != 0;
  io::ChainItem m;
  m.seq = messageSeq(ev.data.data(), ev.data.size());
  m.stamp_us = messageUtime(ev.data.data(), ev.data.size());
  m.recv_us = ev.timestamp_us;
  t.chain->push(m);
  t.recv.push_back(ev.timestamp_us);
  return false;  // its time waits for the chain's verdict
}

/// A numbered channel's chain decided: its sequence numbers, gaps, junk, and the receive times of its messages.
void settleChain(Track& t, Channel& c, std::vector<int64_t>& times) {
  t.chain->finish();
  const io::ChainStats& st = t.chain->stats();
  times.clear();
  for (size_t i = 0; i < t.recv.size(); ++i) {
    if (t.chain->good(i)) times.push_back(t.recv[i]);
  }
  c.good = st.good;
  if (!times.empty()) {
    c.good_first_us = times.front();
    c.good_last_us = times.back();
  }
  c.implausible = st.junkAll();
  c.seq_gaps = st.lost;
  c.seq_back = st.seq_back;
  c.seq_jumps = st.seq_jumps;
  c.time_jumps = st.time_jumps;
  if (!st.started) return;
  c.first_seq = st.first.seq;
  c.first_seq_us = st.first.recv_us;
  c.first_item = st.first;
  c.last_seq = st.last.seq;
  c.last_seq_us = st.last.recv_us;
  c.last_item = st.last;
}

/// The recorder's own events, through the wire check (mocart::decode): a damaged or hostile event is never trusted.
void readOwn(File& f, const LogEvent& ev) {
  if (ev.channel == channels::kLogSource) {
    if (auto m = decode<log_source_t>(ev.data.data(), ev.data.size())) f.source = m->path + " (" + m->writer + ")";
    return;
  }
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

/// A STATUS message, through the wire check.
void readStatus(File& f, const LogEvent& ev) {
  const auto m = decode<status_t>(ev.data.data(), ev.data.size());
  if (!m) return;
  StatusSample s;
  s.at_us = ev.timestamp_us;
  s.pid = m->pid;
  s.process = m->process;
  s.host = m->host;
  s.state = m->state;
  for (int i = 0; i < m->num_counters; ++i) {
    const std::string& n = m->counter_names[static_cast<size_t>(i)];
    const int64_t v = m->counter_values[static_cast<size_t>(i)];
    if (n == "restarts") s.restarts = v;
    if (n == "clock_offset_us") s.clock_offset_us = v;
    if (n == "clock_rtt_us") s.clock_rtt_us = v;
    if (n == "clock_samples") s.clock_samples = v;
    if (n == "clock_pings") s.clock_pings = v;
    if (n == "started_utime") s.started_utime = v;
    if (n == "clock_reference") s.clock_reference = v != 0;
  }
  const std::string key =
      ev.channel == channels::kStatusLegacy ? ev.channel + " " + m->process + "@" + m->host : ev.channel;
  f.statuses[key].push_back(std::move(s));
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
    // A numbering lower than before, or further ahead than the time between allows, started again: losses unknown.
    const io::Link link = io::classify(io::ChainConfig{}, ca.last_item, cb.first_item);
    l.restarted = link == io::Link::kSeqBack || link == io::Link::kSeqJump;
    l.lost = l.restarted ? 0 : satSub(cb.first_seq, ca.last_seq) - 1;
    if (l.restarted || l.lost > 0) b.losses.push_back(l);
  }
  return b;
}

int64_t medianInterval(const std::vector<int64_t>& t) {
  if (t.size() < 3) return 0;
  std::vector<int64_t> d;
  d.reserve(t.size() - 1);
  for (size_t i = 1; i < t.size(); ++i) d.push_back(t[i] - t[i - 1]);
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

/// Messages a channel with this median interval would have sent strictly between a and b (its events at a and b).
int64_t expectedBetween(int64_t a, int64_t b, int64_t median) {
  if (median <= 0) return 0;
  const double n = static_cast<double>(b - a) / static_cast<double>(median);
  return std::max<int64_t>(0, static_cast<int64_t>(std::llround(n)) - 1);
}

/// Events of t in (a, b).
int64_t countIn(const std::vector<int64_t>& t, int64_t a, int64_t b) {
  return std::lower_bound(t.begin(), t.end(), b) - std::upper_bound(t.begin(), t.end(), a);
}

/// A data channel: sensor, estimate, truth or raw (health and the recorder's own events are judged otherwise).
bool isDataChannel(const std::string& c) {
  const channels::Info* i = channels::find(c);
  return i && i->role != channels::Role::kHealth && i->role != channels::Role::kRecorder;
}

std::string statusName(const std::string& key, const StatusSample& s) {
  if (key.rfind(channels::kStatusPrefix, 0) == 0) {
    std::string n = key.substr(std::string(channels::kStatusPrefix).size());
    for (char& ch : n) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    return n;
  }
  return s.process;
}

/// A data channel's arrival times, their median interval and the pause that is a silence.
struct DataChannel {
  const std::vector<int64_t>* t;
  int64_t median, threshold;
};
using DataChannels = std::map<std::string, DataChannel>;

/// The data channels of at least 3 events among the session's arrival times.
DataChannels dataChannels(const std::map<std::string, std::vector<int64_t>>& times) {
  DataChannels data;
  for (const auto& [c, t] : times) {
    if (!isDataChannel(c) || t.size() < 3) continue;
    const int64_t m = medianInterval(t);
    data[c] = {&t, m, std::max<int64_t>(kSilenceMinUs, kSilenceFactor * m)};
  }
  return data;
}

/// The channel (other than c) that kept coming the most in (a, b): at least kKeptComingMin messages and half its
/// own rate over the window. Returns its count (0: none), its name in who.
int64_t keptComing(const DataChannels& data, const std::string& c, int64_t a, int64_t b, std::string& who) {
  int64_t best = 0;
  for (const auto& [x, d] : data) {
    if (x == c) continue;
    const int64_t n = countIn(*d.t, a, b);
    const double expected = d.median > 0 ? static_cast<double>(b - a) / static_cast<double>(d.median) : 0.0;
    if (n >= kKeptComingMin && static_cast<double>(n) >= 0.5 * expected && n > best) {
      best = n;
      who = x;
    }
  }
  return best;
}

/// Silent to the end: others kept coming for longer than the threshold and the end-of-session tolerance.
void silenceToEnd(Report& r, const DataChannels& data, const std::string& c, const DataChannel& d, int64_t log_end) {
  const std::vector<int64_t>& t = *d.t;
  if (log_end - t.back() <= d.threshold + kEndToleranceUs) return;
  Silence s;
  s.channel = c;
  s.from_us = t.back();
  s.to_us = log_end;
  s.to_end = true;
  int64_t others_end = INT64_MIN;
  for (const auto& [x, dx] : data) {
    if (x != c) others_end = std::max(others_end, dx.t->back());
  }
  if (others_end > t.back() + d.threshold + kEndToleranceUs) {
    s.other_count = keptComing(data, c, s.from_us, others_end + 1, s.other);
    s.missing = expectedBetween(s.from_us, others_end, d.median);
    if (s.other_count > 0) r.silences.push_back(s);
  }
}

/// Silences of the data channels while others kept coming, in time order.
void findSilences(Report& r, const DataChannels& data, int64_t log_end) {
  for (const auto& [c, d] : data) {
    const std::vector<int64_t>& t = *d.t;
    for (size_t i = 1; i < t.size(); ++i) {
      if (t[i] - t[i - 1] <= d.threshold) continue;
      Silence s;
      s.channel = c;
      s.from_us = t[i - 1];
      s.to_us = t[i];
      s.other_count = keptComing(data, c, s.from_us, s.to_us, s.other);
      s.missing = expectedBetween(s.from_us, s.to_us, d.median);
      if (s.other_count > 0) r.silences.push_back(s);
    }
    silenceToEnd(r, data, c, d, log_end);
  }
  std::sort(r.silences.begin(), r.silences.end(), [](const Silence& a, const Silence& b) {
    return std::tie(a.from_us, a.channel) < std::tie(b.from_us, b.channel);
  });
}

/// The longest pause of the restarted process's own data channels in [a, b].
void restartGap(const DataChannels& data, Restart& x, const std::string& process, int64_t a, int64_t b) {
  for (const auto& [c, d] : data) {
    const channels::Info* info = channels::find(c);
    if (!info || process.empty() || info->publisher.rfind(process, 0) != 0) continue;
    const std::vector<int64_t>& t = *d.t;
    auto i = std::lower_bound(t.begin(), t.end(), a);
    if (i != t.begin()) --i;  // the pause may start before a
    for (; i + 1 != t.end() && *i <= b; ++i) {
      // The most messages missing (a 1 Hz channel's normal second is no pause), then the longest.
      const int64_t gap = *(i + 1) - *i, missing = expectedBetween(*i, *(i + 1), d.median);
      if (missing > 0 && std::make_pair(missing, gap) > std::make_pair(x.gap_missing, x.gap_to_us - x.gap_from_us)) {
        x.gap_channel = c;
        x.gap_from_us = *i;
        x.gap_to_us = *(i + 1);
        x.gap_missing = missing;
      }
    }
  }
}

/// An instance of a process: its pid and start time (a restarted process in a container may get the same pid).
struct Instance {
  int32_t pid;
  int64_t started;
  size_t first, last;  // indices into its STATUS samples
};

std::vector<Instance> instancesOf(const std::vector<StatusSample>& v) {
  std::vector<Instance> in;
  for (size_t i = 0; i < v.size(); ++i) {
    const auto& s = v[i];
    auto it = std::find_if(in.begin(), in.end(),
                           [&](const Instance& x) { return x.pid == s.pid && x.started == s.started_utime; });
    if (it == in.end()) {
      in.push_back({v[i].pid, v[i].started_utime, i, i});
    } else {
      it->last = i;
    }
  }
  return in;
}

/// Instances one after the other are restarts, instances that overlap are two processes sharing one STATUS channel
/// (a name clash: MOCART_PROCESS_NAME tells them apart). Returns which instances a restart followed.
std::vector<bool> findRestarts(Report& r, const DataChannels& data, const std::string& key,
                               const std::vector<StatusSample>& v, const std::vector<Instance>& in) {
  std::vector<bool> succeeded(in.size(), false);
  for (size_t k = 1; k < in.size(); ++k) {
    const StatusSample& before = v[in[k - 1].last];
    const StatusSample& after = v[in[k].first];
    if (before.at_us > after.at_us) {
      r.clashes.push_back({key, statusName(key, after), before.pid, after.pid});
      continue;
    }
    succeeded[k - 1] = true;
    Restart x;
    x.key = key;
    x.name = statusName(key, after);
    x.at_us = after.at_us;
    x.down_us = after.at_us - before.at_us;
    x.pid_before = before.pid;
    x.pid_after = after.pid;
    x.restarts = after.restarts;
    restartGap(data, x, after.process, before.at_us - kRestartGapBeforeUs, after.at_us + kRestartGapAfterUs);
    r.restarts.push_back(x);
  }
  return succeeded;
}

/// The clock offset an instance last reported (its STATUS samples, latest first), if it measured or answered one.
void lastClock(Report& r, const std::string& key, const std::vector<StatusSample>& v, const Instance& in) {
  std::vector<const StatusSample*> mine;
  for (size_t i = in.first; i <= in.last; ++i) {
    if (v[i].pid == in.pid && v[i].started_utime == in.started) mine.push_back(&v[i]);
  }
  const bool answered =
      std::any_of(mine.begin(), mine.end(), [](const StatusSample* x) { return x->clock_samples > 0; });
  for (auto it = mine.rbegin(); it != mine.rend(); ++it) {
    const StatusSample& x = **it;
    if (!x.clock_reference && x.clock_samples <= 0 && (answered || x.clock_pings <= 0)) continue;
    ClockOffset c;
    c.key = key;
    c.name = statusName(key, x);
    c.process = x.process;
    c.host = x.host;
    c.pid = x.pid;
    c.reference = x.clock_reference;
    c.offset_us = x.clock_offset_us;
    c.rtt_us = x.clock_rtt_us;
    c.samples = x.clock_samples;
    c.warn = !c.reference && std::llabs(c.offset_us) > r.options.clock_warn_us;
    r.clocks.push_back(c);
    break;
  }
}

/// Restarts, crashes and clocks of the processes on one STATUS channel.
void judgeProcess(Report& r, const DataChannels& data, const std::string& key, const std::vector<StatusSample>& v,
                  int64_t log_end) {
  const std::vector<Instance> in = instancesOf(v);
  const std::vector<bool> succeeded = findRestarts(r, data, key, v, in);
  for (size_t k = 0; k < in.size(); ++k) {
    if (succeeded[k]) continue;
    const StatusSample& last = v[in[k].last];
    if (last.state != "stopping" && last.state != "finished" && log_end - last.at_us > kStatusEndUs) {
      r.crashes.push_back({key, statusName(key, last), last.state, last.at_us, last.pid});
    }
    lastClock(r, key, v, in[k]);
  }
}

/// Restarts, silences, crashes and clock offsets over the whole session (the files in recording order).
void judgeSession(Report& r) {
  std::map<std::string, std::vector<int64_t>> times;
  std::map<std::string, std::vector<StatusSample>> statuses;
  for (const File& f : r.files) {
    for (const auto& [c, t] : f.times) times[c].insert(times[c].end(), t.begin(), t.end());
    for (const auto& [k, v] : f.statuses) statuses[k].insert(statuses[k].end(), v.begin(), v.end());
  }
  for (auto& [c, t] : times) std::stable_sort(t.begin(), t.end());  // a split's files may overlap by a few us
  const DataChannels data = dataChannels(times);
  findSilences(r, data, r.last_us);
  for (const auto& [key, v] : statuses) judgeProcess(r, data, key, v, r.last_us);
  std::sort(r.restarts.begin(), r.restarts.end(),
            [](const Restart& a, const Restart& b) { return std::tie(a.at_us, a.key) < std::tie(b.at_us, b.key); });
}

}  // namespace

File readFile(const std::string& path, const std::function<void(int64_t bytes_read)>& on_read) {
  File f;
  f.path = path;
  LogReader r(path);
  LogEvent ev;
  std::map<std::string, Track> tracks;
  while (r.next(ev)) {
    if (on_read) on_read(r.position());
    readOwn(f, ev);
    Channel& c = f.channels[ev.channel];
    countEvent(c, ev);
    auto k = tracks.find(ev.channel);
    if (k == tracks.end()) k = tracks.emplace(ev.channel, trackOf(ev.channel)).first;
    Track& t = k->second;
    const bool now = judgeEvent(t, c, ev);
    if (now) f.times[ev.channel].push_back(ev.timestamp_us);
    if (now && t.kind == 2) readStatus(f, ev);
    f.first_us = std::min(f.first_us, ev.timestamp_us);
    f.last_us = std::max(f.last_us, ev.timestamp_us);
  }
  for (auto& [name, t] : tracks) {
    Channel& c = f.channels[name];
    if (t.chain) {
      std::vector<int64_t> times;
      settleChain(t, c, times);
      if (t.kind != 0) f.times[name] = std::move(times);  // a foreign channel's times are not judged
    } else {
      c.good = c.events - c.undecodable.n;
      c.good_first_us = c.first_us;
      c.good_last_us = c.last_us;
    }
  }
  f.events = r.stats().events;
  f.bytes = r.stats().bytes;
  f.damage = r.damageReport();
  f.chunks = r.stats().chunks;
  f.chunked_events = r.stats().chunked_events;
  f.chunk_file_bytes = r.stats().chunk_file_bytes;
  f.chunk_plain_bytes = r.stats().chunk_plain_bytes;
  return f;
}

Report summarize(const std::vector<std::string>& paths, const Options& o) {
  Report r;
  r.options = o;
  int64_t total = 0, before = 0;
  for (const auto& p : paths) {
    std::error_code ec;
    const auto n = std::filesystem::file_size(p, ec);
    if (!ec) total += static_cast<int64_t>(n);
  }
  for (const auto& p : paths) {
    std::function<void(int64_t)> on_read;
    if (o.on_progress) on_read = [&](int64_t b) { o.on_progress(before + b, total); };
    r.files.push_back(readFile(p, on_read));
    before += r.files.back().bytes;
  }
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
    r.seq_gaps = satAdd(r.seq_gaps, c.seq_gaps);
    r.implausible = satAdd(r.implausible, c.implausible.n);
    r.undecodable = satAdd(r.undecodable, c.undecodable.n);
  }
  for (size_t k = 0; k + 1 < r.recordings.size(); ++k) {
    r.between.push_back(lossesBetween(r.recordings, k));
    for (const Loss& l : r.between.back().losses) {
      r.lost_between = satAdd(r.lost_between, l.lost);
      if (l.restarted) ++r.restarted_between;
    }
  }
  for (const Recording& rec : r.recordings) {
    for (const auto& [name, c] : rec.channels) {
      r.seq_back = satAdd(r.seq_back, c.seq_back);
      r.seq_jumps = satAdd(r.seq_jumps, c.seq_jumps);
      r.time_jumps = satAdd(r.time_jumps, c.time_jumps);
    }
  }
  judgeSession(r);
  return r;
}

int exitCode(const Report& r) { return r.faulty() ? kExitFailed : kExitOk; }

namespace {

void renderRecording(std::string& o, const Report& r, size_t k) {
  const Recording& rec = r.recordings[k];
  const File& f0 = r.files[rec.files.front()];
  const File& fl = r.files[rec.files.back()];
  std::string names;
  for (size_t i : rec.files) names += (names.empty() ? "" : ", ") + r.files[i].path;
  if (!f0.has_meta && !f0.source.empty()) {
    appendf(o,
            "recording %zu: %s: mocart-offline's output, computed from %s (LOG_SOURCE: readers of the session read "
            "both)\n",
            k + 1, names.c_str(), f0.source.c_str());
  } else if (!f0.has_meta) {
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

/// Seconds since the session's first event.
double at(const Report& r, int64_t us) { return static_cast<double>(us - r.first_us) * 1e-6; }

/// The junk and the numbering's jumps, per channel.
void renderJunk(std::string& o, const Report& r) {
  for (const auto& [name, c] : r.channels) {
    if (c.implausible.n > 0)
      appendf(o, "JUNK: %s: %" PRId64 " messages with implausible seq/stamps (%s): not counted as gaps\n", name.c_str(),
              c.implausible.n, session_log::when(c.implausible, r.first_us).c_str());
    if (c.undecodable.n > 0)
      appendf(o, "JUNK: %s: %" PRId64 " messages that do not decode (%s)\n", name.c_str(), c.undecodable.n,
              session_log::when(c.undecodable, r.first_us).c_str());
    if (c.seq_jumps > 0)
      appendf(o,
              "SEQ JUMP: %s: the sequence number went on far ahead %" PRId64 " time(s) (renumbered: losses unknown)\n",
              name.c_str(), c.seq_jumps);
    if (c.time_jumps > 0)
      appendf(o, "STAMP JUMP: %s: the stamps went on elsewhere %" PRId64 " time(s) while the numbering continued\n",
              name.c_str(), c.time_jumps);
  }
}

void renderVerdicts(std::string& o, const Report& r) {
  renderJunk(o, r);
  for (const auto& [name, c] : r.channels) {
    if (c.seq_back > 0)
      appendf(o, "SEQ BACK: %s: the sequence number went back %" PRId64 " time(s) (a restarted publisher?)\n",
              name.c_str(), c.seq_back);
  }
  for (const Restart& x : r.restarts) {
    appendf(o, "RESTART: %s restarted at t=%.1f s (pid %d -> %d; %.1f s since its previous STATUS", x.name.c_str(),
            at(r, x.at_us), x.pid_before, x.pid_after, static_cast<double>(x.down_us) * 1e-6);
    if (x.restarts >= 0) appendf(o, "; restarts %" PRId64, x.restarts);
    o += ")";
    if (!x.gap_channel.empty()) {
      appendf(o, "; its %s paused %.1f-%.1f s (%.3f s, about %" PRId64 " messages missing)", x.gap_channel.c_str(),
              at(r, x.gap_from_us), at(r, x.gap_to_us), static_cast<double>(x.gap_to_us - x.gap_from_us) * 1e-6,
              x.gap_missing);
    }
    o += "\n";
  }
  for (const Silence& s : r.silences) {
    if (s.to_end) {
      appendf(o, "SILENT: %s silent from %.1f s to the end of the log at %.1f s (%.1f s)", s.channel.c_str(),
              at(r, s.from_us), at(r, s.to_us), static_cast<double>(s.to_us - s.from_us) * 1e-6);
    } else {
      appendf(o, "SILENT: %s silent %.1f-%.1f s (%.1f s)", s.channel.c_str(), at(r, s.from_us), at(r, s.to_us),
              static_cast<double>(s.to_us - s.from_us) * 1e-6);
    }
    appendf(o, " while %s kept coming (%" PRId64 " messages); about %" PRId64 " of its messages missing\n",
            s.other.c_str(), s.other_count, s.missing);
  }
  for (const Clash& c : r.clashes) {
    appendf(o,
            "NAME CLASH: %s: processes %d and %d publish on %s at the same time (give them distinct "
            "MOCART_PROCESS_NAME)\n",
            c.name.c_str(), c.pid_a, c.pid_b, c.key.c_str());
  }
  for (const Crash& c : r.crashes) {
    appendf(o, "CRASHED?: %s (pid %d): last STATUS at %.1f s said %s: crashed? (the log goes on to %.1f s)\n",
            c.name.c_str(), c.pid, at(r, c.last_us), c.state.c_str(), at(r, r.last_us));
  }
  if (!r.clocks.empty()) {
    appendf(o, "clock offsets to the reference (from STATUS; warned above %" PRId64 " us):\n", r.options.clock_warn_us);
    for (const ClockOffset& c : r.clocks) {
      if (c.reference) {
        appendf(o, "  %-12s %s@%s pid %d: the clock reference\n", c.name.c_str(), c.process.c_str(), c.host.c_str(),
                c.pid);
      } else if (c.samples <= 0) {
        appendf(o, "  %-12s %s@%s pid %d: unknown (its pings were never answered: no mocart-record on the bus?)\n",
                c.name.c_str(), c.process.c_str(), c.host.c_str(), c.pid);
      } else {
        appendf(o, "  %-12s %s@%s pid %d: %+" PRId64 " us (rtt %" PRId64 " us, %" PRId64 " samples)%s\n",
                c.name.c_str(), c.process.c_str(), c.host.c_str(), c.pid, c.offset_us, c.rtt_us, c.samples,
                c.warn ? "  WARNING" : "");
      }
    }
    for (const ClockOffset& c : r.clocks) {
      if (c.warn)
        appendf(o, "CLOCK WARNING: %s's clock is %+" PRId64 " us off the reference's (above %" PRId64 " us)\n",
                c.name.c_str(), c.offset_us, r.options.clock_warn_us);
    }
  }
  if (r.faulty()) {
    appendf(o,
            "verdict: FAULTY: %" PRId64 " seq gap(s), %" PRId64 " seq back, %" PRId64
            " lost between recordings, %zu "
            "restart(s), %zu silence(s), %zu crash(es)",
            r.seq_gaps, r.seq_back, satAdd(r.lost_between, r.restarted_between), r.restarts.size(), r.silences.size(),
            r.crashes.size());
    if (r.implausible || r.undecodable || r.seq_jumps || r.time_jumps)
      appendf(o, ", %" PRId64 " junk message(s), %" PRId64 " seq jump(s), %" PRId64 " stamp jump(s)",
              satAdd(r.implausible, r.undecodable), r.seq_jumps, r.time_jumps);
    o += "\n";
  } else {
    o += "verdict: clean (no loss, restart, silence or crash)\n";
  }
}

}  // namespace

std::string render(const Report& r) {
  std::string o;
  for (const File& f : r.files) {
    const double span = f.events ? static_cast<double>(f.last_us - f.first_us) * 1e-6 : 0.0;
    appendf(o, "%s: %" PRId64 " events, %" PRId64 " bytes, %.1f s\n", f.path.c_str(), f.events, f.bytes, span);
    if (f.chunks) {
      appendf(o,
              "  log chunks: %" PRId64 " holding %" PRId64 " events in %" PRId64 " bytes (%" PRId64
              " as a plain log: %.2fx); the channels' bytes below are their payloads\n",
              f.chunks, f.chunked_events, f.chunk_file_bytes, f.chunk_plain_bytes,
              static_cast<double>(f.chunk_plain_bytes) / static_cast<double>(std::max<int64_t>(1, f.chunk_file_bytes)));
    }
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
    // The rate of the stream itself: its junk left out (all events on a channel loginfo does not judge).
    const bool judged = channels::isMocart(name);
    const int64_t n = judged ? c.good : c.events;
    const double s = static_cast<double>(judged ? c.good_last_us - c.good_first_us : c.last_us - c.first_us) * 1e-6;
    appendf(o, "%-22s %9" PRId64 " %9.1f %10" PRId64 " %9s  %016" PRIx64 "   %s\n", name.c_str(), c.events,
            s > 0 && n > 1 ? static_cast<double>(n - 1) / s : 0.0, c.bytes,
            c.last_seq >= 0 ? std::to_string(c.seq_gaps).c_str() : "-",
            c.fingerprints.empty() ? 0 : *c.fingerprints.begin(),
            channels::isMocart(name) ? "" : "(not a mocart channel: skipped)");
  }
  appendf(o, "unknown-channel events: %" PRId64 "\n", r.unknown_events);
  appendf(o, "seq gaps (messages lost before the log): %" PRId64 "\n", r.seq_gaps);
  if (r.implausible || r.undecodable)
    appendf(o,
            "junk (messages not of their channel's stream): %" PRId64 " with implausible seq/stamps, %" PRId64
            " that do not decode\n",
            r.implausible, r.undecodable);
  if (r.recordings.size() > 1) {
    for (const Between& b : r.between) renderBetween(o, r, b);
    appendf(o, "lost between recordings: %" PRId64 "\n", r.lost_between);
  }
  renderVerdicts(o, r);
  for (const File& f : r.files) {
    if (f.damage.empty()) continue;
    const bool many = r.files.size() > 1;
    appendf(o, "DAMAGE: %s%s%s\n", many ? f.path.c_str() : "", many ? ": " : "", f.damage.c_str());
  }
  return o;
}

}  // namespace mocart::tools::loginfo
