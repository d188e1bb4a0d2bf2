#include "mocart/io/stream_chain.hpp"

#include "mocart/core/safe_math.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace mocart::io {

Link classify(const ChainConfig& c, const ChainItem& a, const ChainItem& b) {
  const int64_t dseq = satSub(b.seq, a.seq);
  if (dseq < 1) return Link::kSeqBack;
  const double missing = static_cast<double>(dseq - 1);
  const int64_t drecv = satSub(b.recv_us, a.recv_us);
  const int64_t dstamp = satSub(b.stamp_us, a.stamp_us);
  // The time between the two: the receive times' or the stamps' (they agree to max_offset_jump_us, below).
  const double dt_s = static_cast<double>(std::max<int64_t>({drecv, dstamp, 0})) * 1e-6;
  if (missing > dt_s * c.max_rate_hz + static_cast<double>(c.gap_slack)) return Link::kSeqJump;
  // The stamp moves with the receive time: a stale copy (received now, stamped then) moves it by the age of its
  // stamp. A whole-session output written at the end with one receive time moves it by its own interval per link.
  if (dstamp < -c.stamp_back_us || satAbsDiff(drecv, dstamp) > c.max_offset_jump_us) return Link::kStamp;
  for (int i = 0; i < std::min(c.counters, kChainCounters); ++i) {
    const ChainCounter& k = c.counter[static_cast<size_t>(i)];
    const double va = a.v[static_cast<size_t>(i)], vb = b.v[static_cast<size_t>(i)];
    if (std::isnan(va) || std::isnan(vb)) continue;  // unknown (a method still initialising): not compared
    const double dv = vb - va;
    if (!std::isfinite(dv) || (k.rising && dv < 1.0) || std::abs(dv) > dt_s * k.max_rate_per_s + k.slack) {
      return Link::kCounter;
    }
  }
  return dseq == 1 ? Link::kPlain : Link::kGap;
}

void Tally::add(int64_t t_us) {
  if (n == 0) first_us = t_us;
  last_us = t_us;
  n = satAdd(n, 1);
}

void Tally::add(const Tally& o) {
  if (o.n == 0) return;
  if (n == 0 || o.first_us < first_us) first_us = o.first_us;
  if (n == 0 || o.last_us > last_us) last_us = o.last_us;
  n = satAdd(n, o.n);
}

const char* junkName(Junk j) {
  switch (j) {
    case Junk::kSeq: return "seq";
    case Junk::kStamp: return "stamp";
    case Junk::kCounter: return "counter";
  }
  return "?";
}

int64_t ChainStats::junkTotal() const { return junkAll().n; }

Tally ChainStats::junkAll() const {
  Tally t;
  for (const Tally& j : junk) t.add(j);
  return t;
}

StreamChain::StreamChain(ChainConfig c) : cfg_(c) {
  cfg_.confirm = std::max(1, cfg_.confirm);
  cfg_.max_pending = std::max<size_t>(cfg_.max_pending, static_cast<size_t>(cfg_.confirm) + 1);
}

void StreamChain::push(const ChainItem& m) {
  Entry e;
  e.m = m;
  e.k = static_cast<int64_t>(verdict_.size());
  verdict_.push_back(kWaiting);
  offer(e);
}

double StreamChain::roughness(const ChainItem& a, const ChainItem& b) const {
  // In microseconds: how far the stamp's step is from the receive time's, plus each counter's change as the time it
  // takes at its largest rate.
  double r = static_cast<double>(satAbsDiff(satSub(b.recv_us, a.recv_us), satSub(b.stamp_us, a.stamp_us)));
  for (int i = 0; i < std::min(cfg_.counters, kChainCounters); ++i) {
    const auto u = static_cast<size_t>(i);
    const double dv = std::abs(b.v[u] - a.v[u]);
    if (std::isfinite(dv) && cfg_.counter[u].max_rate_per_s > 0) r += dv / cfg_.counter[u].max_rate_per_s * 1e6;
  }
  return r;
}

void StreamChain::offer(Entry e) {
  e.apred = e.rpred = kNone;
  e.rough = 0;
  e.run = 1;
  e.arun = 0;
  // Toward the chain: the most plain links since the last gap; of equals, the fewest missing messages, then the
  // smoothest step (its stamp moved most like the receive time, its counters least): a copy of the next message
  // with a stamp or a count a little off loses to the message itself.
  int64_t best_seq = 0;
  auto toward = [&](int64_t k, int pred_arun, const ChainItem& pm, Link l) {
    const int arun = l == Link::kPlain ? pred_arun + 1 : 1;
    const double rough = roughness(pm, e.m);
    if (e.apred == kNone || std::make_tuple(arun, pm.seq, -rough) > std::make_tuple(e.arun, best_seq, -e.rough)) {
      e.apred = k, e.arun = arun, best_seq = pm.seq, e.rough = rough;
    }
  };
  if (has_head_) {
    const Link l = classify(cfg_, head_, e.m);
    if (linked(l)) toward(kHead, head_arun_, head_, l);
  }
  for (auto it = pending_.rbegin(); it != pending_.rend(); ++it) {
    const Link l = classify(cfg_, it->m, e.m);
    if (!linked(l)) continue;
    if (it->apred != kNone) toward(it->k, it->arun, it->m, l);
    if (l == Link::kPlain && it->run + 1 > e.run) e.run = it->run + 1, e.rpred = it->k;
  }
  pending_.push_back(e);
  // A message joins once a plain link follows it and, after a gap or a new numbering, `confirm` of them.
  const int need = cfg_.confirm + 1;
  if (e.apred >= 0 && e.arun >= need) {
    acceptUpTo(e.apred, true);
  } else if (e.apred == kNone && e.rpred >= 0 && e.run >= need) {
    // A new numbering: the chain's own messages still waiting (its last ones, no plain link after them) go first.
    const Entry* tail = nullptr;
    for (const Entry& p : pending_) {
      if (p.apred != kNone && p.arun >= need && (!tail || p.arun >= tail->arun)) tail = &p;
    }
    if (tail) {
      acceptUpTo(tail->k, true);
    } else {
      acceptUpTo(e.rpred, false);
    }
  } else if (pending_.size() > cfg_.max_pending) {
    evictOldest();
  }
}

const StreamChain::Entry* StreamChain::at(int64_t k) const {
  if (pending_.empty() || k < pending_.front().k || k > pending_.back().k) return nullptr;
  return &pending_[static_cast<size_t>(k - pending_.front().k)];
}

void StreamChain::count(const ChainItem& prev, const ChainItem& m) {
  switch (classify(cfg_, prev, m)) {
    case Link::kPlain: break;
    case Link::kGap:
      ++stats_.gaps;
      stats_.lost = satAdd(stats_.lost, satSub(m.seq, prev.seq) - 1);
      break;
    case Link::kSeqBack: ++stats_.seq_back; break;
    case Link::kSeqJump: ++stats_.seq_jumps; break;
    case Link::kStamp:
    case Link::kCounter: ++stats_.time_jumps; break;
  }
}

void StreamChain::acceptUpTo(int64_t last, bool anchored) {
  std::vector<int64_t> members;
  for (int64_t k = last; k >= 0;) {
    const Entry* e = at(k);
    if (!e) break;  // its predecessor was evicted: the chain starts here
    members.push_back(k);
    k = anchored ? e->apred : e->rpred;
  }
  std::reverse(members.begin(), members.end());
  const Entry* end = at(last);
  const int run = anchored ? end->arun : end->run;
  ChainItem prev = head_;
  bool have_prev = has_head_;
  size_t next = 0;
  std::vector<Entry> rest;
  for (const Entry& e : pending_) {
    if (e.k > last) {
      rest.push_back(e);
    } else if (next < members.size() && e.k == members[next]) {
      ++next;
      if (have_prev) {
        count(prev, e.m);
      } else if (!stats_.started) {
        stats_.started = true;
        stats_.first = e.m;
      }
      verdict_[static_cast<size_t>(e.k)] = kGood;
      ++stats_.good;
      prev = e.m;
      have_prev = true;
    } else {
      junk(e, have_prev ? &prev : nullptr);
    }
  }
  head_ = prev;
  has_head_ = true;
  head_arun_ = run;
  stats_.last = head_;
  pending_.clear();
  for (Entry& e : rest) offer(e);  // again, toward the chain's new last message
}

void StreamChain::junk(const Entry& e, const ChainItem* prev) {
  Junk why = Junk::kSeq;
  if (prev) {
    const Link l = classify(cfg_, *prev, e.m);
    if (l == Link::kStamp) why = Junk::kStamp;
    if (l == Link::kCounter) why = Junk::kCounter;
  }
  verdict_[static_cast<size_t>(e.k)] = kJunkVerdict;
  stats_.junk[static_cast<size_t>(why)].add(e.m.recv_us);
}

void StreamChain::evictOldest() {
  const Entry& e = pending_.front();
  if (e.apred != kNone && e.arun >= cfg_.confirm + 1) {  // the chain's next message, waiting for a plain link only
    acceptUpTo(e.k, true);
    return;
  }
  junk(e, has_head_ ? &head_ : nullptr);
  pending_.pop_front();
}

void StreamChain::finish() {
  const int need = cfg_.confirm + 1;
  for (;;) {
    // The chain's end: its messages after the last one a plain link followed (when confirmed: not a lone gap).
    const Entry* best = nullptr;  // the longest run to the end; of equals the smoothest, then the first
    for (const Entry& e : pending_) {
      if (e.apred != kNone && e.arun >= need &&
          (!best || e.arun > best->arun || (e.arun == best->arun && e.rough < best->rough))) {
        best = &e;
      }
    }
    if (best) {
      acceptUpTo(best->k, true);
      continue;
    }
    if (has_head_ || pending_.empty()) break;
    // The chain never started (a short channel, or junk only): its longest run (the first of the longest) is it.
    const Entry* longest = &pending_.front();
    for (const Entry& e : pending_) {
      if (e.run > longest->run) longest = &e;
    }
    acceptUpTo(longest->k, false);
  }
  for (const Entry& e : pending_) junk(e, has_head_ ? &head_ : nullptr);
  pending_.clear();
}

}  // namespace mocart::io
