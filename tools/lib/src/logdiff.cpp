#include "mocart/tools/logdiff.hpp"

#include "mocart/io/regex.hpp"

#include "mocart/logio.hpp"
#include "mocart/seq.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>

namespace mocart::tools::logdiff {
namespace {

int64_t seqOf(const std::vector<uint8_t>& d) { return messageSeq(d.data(), d.size()); }

bool allCarrySeq(const std::vector<std::vector<uint8_t>>* v) {
  return !v || std::all_of(v->begin(), v->end(), [](const std::vector<uint8_t>& m) { return seqOf(m) >= 0; });
}

ChannelDiff byPosition(const std::string& ch, const std::vector<std::vector<uint8_t>>* va,
                       const std::vector<std::vector<uint8_t>>* vb);

/// A channel whose messages carry no sequence number (SESSION_INFO, foreign types) is compared by position: A's
/// messages must all be in B, in order; B may lack the last ones (counted as missing).
ChannelDiff bySeqWithoutSeq(const std::string& ch, const std::vector<std::vector<uint8_t>>& va,
                            const std::vector<std::vector<uint8_t>>* vb) {
  ChannelDiff d = byPosition(ch, &va, vb);
  d.missing = std::max<int64_t>(0, d.in_a - d.in_b);
  d.only_in_b = std::max<int64_t>(0, d.in_b - d.in_a);
  d.first_diff = -1;
  return d;
}

ChannelDiff bySeq(const std::string& ch, const std::vector<std::vector<uint8_t>>& va,
                  const std::vector<std::vector<uint8_t>>* vb) {
  if (!allCarrySeq(&va) || !allCarrySeq(vb)) return bySeqWithoutSeq(ch, va, vb);
  ChannelDiff d;
  d.channel = ch;
  d.in_a = static_cast<int64_t>(va.size());
  std::map<int64_t, const std::vector<uint8_t>*> ia;
  for (const auto& m : va) ia[seqOf(m)] = &m;
  if (vb) {
    d.in_b = static_cast<int64_t>(vb->size());
    for (const auto& m : *vb) {
      const auto f = ia.find(seqOf(m));
      if (f == ia.end()) {
        ++d.only_in_b;
        continue;
      }
      if (*f->second != m && d.differ++ < 3) d.differing_seqs.push_back(f->first);
    }
  }
  d.missing = std::max<int64_t>(0, d.in_a - d.in_b);
  return d;
}

ChannelDiff byPosition(const std::string& ch, const std::vector<std::vector<uint8_t>>* va,
                       const std::vector<std::vector<uint8_t>>* vb) {
  ChannelDiff d;
  d.channel = ch;
  d.in_a = va ? static_cast<int64_t>(va->size()) : 0;
  d.in_b = vb ? static_cast<int64_t>(vb->size()) : 0;
  const int64_t n = std::min(d.in_a, d.in_b);
  for (int64_t i = 0; i < n; ++i) {
    if ((*va)[static_cast<size_t>(i)] != (*vb)[static_cast<size_t>(i)] && d.differ++ == 0) d.first_diff = i;
  }
  if (d.differ == 0 && d.in_a != d.in_b) d.first_diff = n;
  return d;
}

const std::vector<std::vector<uint8_t>>* find(const Messages& m, const std::string& ch) {
  const auto it = m.find(ch);
  return it == m.end() ? nullptr : &it->second;
}

}  // namespace

Messages load(const std::string& path, const std::string& channels_re, std::string* damage) {
  const std::regex re = channelRegex(channels_re, "--channels");
  Messages m;
  LogReader r(path);
  LogEvent ev;
  while (r.next(ev)) {
    if (std::regex_match(ev.channel, re)) m[ev.channel].push_back(ev.data);
  }
  if (damage) *damage = r.damageReport();
  return m;
}

Verdict compare(const Messages& a, const Messages& b, const Options& opt) {
  Verdict v;
  v.by_seq = opt.by_seq;
  if (opt.by_seq) {
    // Channels of A only: B may lack messages (counted), but messages in B that A lacks are a difference.
    for (const auto& [ch, va] : a) {
      v.channels.push_back(bySeq(ch, va, find(b, ch)));
      const ChannelDiff& d = v.channels.back();
      v.compared += d.in_b - d.only_in_b;
      v.differ += d.differ;
      v.missing += d.missing;
      v.only_in_b += d.only_in_b;
    }
    v.same = v.differ == 0 && v.only_in_b == 0 && v.missing <= opt.max_missing;
    return v;
  }
  std::set<std::string> names;
  for (const auto& [k, unused] : a) names.insert(k);
  for (const auto& [k, unused] : b) names.insert(k);
  for (const auto& ch : names) {
    v.channels.push_back(byPosition(ch, find(a, ch), find(b, ch)));
    v.differ += v.channels.back().differ;
    v.same = v.same && v.channels.back().same();
  }
  return v;
}

Verdict compareLogs(const std::string& a, const std::string& b, const Options& opt) {
  std::string damage_a, damage_b;
  const Messages ma = load(a, opt.channels, &damage_a), mb = load(b, opt.channels, &damage_b);
  if (!damage_a.empty()) spdlog::warn("{}: {}", a, damage_a);
  if (!damage_b.empty()) spdlog::warn("{}: {}", b, damage_b);
  return compare(ma, mb, opt);
}

void report(const Verdict& v, const Options& opt) {
  for (const ChannelDiff& d : v.channels) {
    if (v.by_seq) {
      for (int64_t s : d.differing_seqs) spdlog::error("{}: message seq {} differs", d.channel, s);
      spdlog::info("{}: {} in A, {} in B{}", d.channel, d.in_a, d.in_b,
                   d.missing > 0 ? " (" + std::to_string(d.missing) + " missing from B)" : "");
    } else if (d.same()) {
      spdlog::info("{}: {} messages identical", d.channel, d.in_a);
    } else {
      spdlog::error("{}: {} vs {} messages, {} differ, first difference at message {}", d.channel, d.in_a, d.in_b,
                    d.differ, d.first_diff);
    }
  }
  if (v.by_seq) {
    spdlog::info("{} messages compared by sequence number: {} differ; {} missing from B; {} in B only", v.compared,
                 v.differ, v.missing, v.only_in_b);
  } else if (v.channels.empty()) {
    spdlog::warn("no channel matches '{}'", opt.channels);
  }
}

}  // namespace mocart::tools::logdiff
