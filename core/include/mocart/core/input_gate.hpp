// The input gate: decides, from stamps and sequence numbers alone, whether a sample may enter the time order.
// Pure: no clock; "now" is what the inputs themselves say.
//
// A stream is *established* once it has given `confirm_samples` consecutive, mutually consistent samples
// (sequence numbers rising by 1 to max_warmup_seq_step, stamps rising by at most max_lead_s): a real stream's first
// messages are consecutive, where junk's numbers (random bytes, stale copies of another time) are not. After that a
// sample is
// admitted when its sequence number continues the stream's numbering (within max_seq_jump either way) and its stamp
// lies within [newest - max_lag_s, newest + max_lead_s] of the newest admitted input of any stream. Anything else
// is held as a *candidate*: a lone wild stamp or sequence number never confirms and is dropped (counted as
// quarantined) once its stream has moved on; a genuine new numbering (a sensor restart) confirms and is admitted
// whole, counted as a restart. A confirmed candidate far from the other inputs is admitted only if nothing else was
// admitted while it built up (every input went silent and came back at a new time: a time jump); otherwise it is
// the outlier and stays quarantined; if it also starts a new numbering on every stream it is a new session (the
// `new_session` flag of its first sample: whatever came before, junk or another session, is not continued). No
// sample is lost by being held: confirmed candidates are admitted whole. Under a flood of junk the candidates that
// grow are kept: a full set of candidates loses its shortest one (then the one extended longest ago).
#pragma once

#include "mocart/core/safe_math.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace mocart {

struct InputGateConfig {
  double max_lead_s = 2.0;      ///< a sample further ahead of the newest admitted input (any stream) is held, s
  double max_lag_s = 10.0;      ///< a sample further behind the newest admitted input is held, s
  int64_t max_seq_jump = 1000;  ///< a larger sequence step (forward or back) is a new numbering (restart), messages
  int confirm_samples = 3;      ///< consistent samples in a row that (re)establish a stream
  int64_t max_warmup_seq_step = 10;  ///< while (re)establishing, each sequence step is 1 to this many messages
};

template <int N>
struct InputGateCounters {
  std::array<int64_t, N> quarantined{};  ///< samples dropped as implausible (never confirmed)
  std::array<int64_t, N> restarts{};     ///< new numberings confirmed on an established stream
  int64_t time_jumps = 0;                ///< the session's time re-anchored after every input went silent
  int64_t new_sessions = 0;              ///< time jumps that came with a new numbering: new sessions
  int64_t duplicates = 0;                ///< exact repeats of a held sample
};

template <class T, int N>
class InputGate {
 public:
  struct Admitted {
    int stream;
    T item;
    bool restart;      ///< first sample of a new numbering on an established stream
    bool new_session;  ///< first sample of a time jump whose stream starts a new numbering: a new session
  };

  explicit InputGate(InputGateConfig c)
      : cfg_(c),
        lead_us_(secondsToUs(c.max_lead_s)),
        lag_us_(secondsToUs(c.max_lag_s)),
        confirm_(static_cast<size_t>(std::max(1, c.confirm_samples))) {}

  /// One sample; appends whatever it admits (nothing, itself, or a whole confirmed candidate) to out.
  void offer(int s, int64_t t, int64_t seq, T item, std::vector<Admitted>& out) {
    Track& k = tracks_[s];
    if (k.established && follows(k, seq, t)) {
      if (!k.cands.empty()) absorbFollowers(s, out);
      admit(s, Sample{t, seq, std::move(item)}, false, false, out);
      return;
    }
    for (Candidate& c : k.cands) {
      const Sample& l = c.samples.back();
      if (seq == l.seq && t == l.t) {
        ++counters_.duplicates;
        return;
      }
    }
    size_t idx = k.cands.size();
    for (size_t i = 0; i < k.cands.size(); ++i) {
      const Sample& l = k.cands[i].samples.back();
      if (seq > l.seq && absDiff(seq, l.seq) <= static_cast<uint64_t>(cfg_.max_warmup_seq_step) && t > l.t &&
          absDiff(t, l.t) <= static_cast<uint64_t>(lead_us_)) {
        idx = i;
        break;
      }
    }
    if (idx == k.cands.size()) {
      if (k.cands.size() >= kMaxCandidates) {
        // Evict the shortest candidate, of those the one extended longest ago: a genuine stream's chain grows,
        // junk's mostly does not.
        auto oldest = std::min_element(k.cands.begin(), k.cands.end(), [](const Candidate& a, const Candidate& b) {
          return a.samples.size() != b.samples.size() ? a.samples.size() < b.samples.size() : a.last_ext < b.last_ext;
        });
        counters_.quarantined[s] += static_cast<int64_t>(oldest->samples.size());
        k.cands.erase(oldest);
        idx = k.cands.size();
      }
      k.cands.push_back(Candidate{{}, admitted_total_, 0});
    }
    Candidate& c = k.cands[idx];
    c.samples.push_back(Sample{t, seq, std::move(item)});
    c.last_ext = ++ext_clock_;
    c.stream_admitted_at_ext = k.admitted;
    tryPromote(s, idx, out);
  }

  /// End of input: candidates consistent with the session's time are admitted, the rest counted as quarantined.
  void flush(std::vector<Admitted>& out) {
    for (int s = 0; s < N; ++s) {
      Track& k = tracks_[s];
      std::stable_sort(k.cands.begin(), k.cands.end(),
                       [](const Candidate& a, const Candidate& b) { return a.samples.size() > b.samples.size(); });
      while (!k.cands.empty()) {
        if (!have_ref_ || timeOk(k.cands.front().samples.back().t)) {
          promote(s, 0, false, out);
        } else {
          counters_.quarantined[s] += static_cast<int64_t>(k.cands.front().samples.size());
          k.cands.erase(k.cands.begin());
        }
      }
    }
  }

  /// Samples currently held as candidates.
  size_t held() const {
    size_t n = 0;
    for (const Track& k : tracks_)
      for (const Candidate& c : k.cands) n += c.samples.size();
    return n;
  }
  bool established(int s) const { return tracks_[s].established; }
  const InputGateCounters<N>& counters() const { return counters_; }

 private:
  static constexpr size_t kMaxCandidates = 16;
  struct Sample {
    int64_t t, seq;
    T item;
  };
  struct Candidate {
    std::vector<Sample> samples;
    int64_t admitted_at_start;  // admitted_total_ when it began
    int64_t last_ext = 0;       // ext_clock_ at its last extension
    int64_t stream_admitted_at_ext = 0;
  };
  struct Track {
    bool established = false;
    int64_t seq = 0;  // highest sequence number of the current numbering
    int64_t admitted = 0;
    std::vector<Candidate> cands;
  };

  bool timeOk(int64_t t) const { return !have_ref_ || (t <= satAdd(ref_, lead_us_) && t >= satSub(ref_, lag_us_)); }

  /// Not a continuation of the stream's numbering: back (a genuine stream never goes back in a jump forward in time)
  /// or further ahead than max_seq_jump.
  bool newNumbering(const Track& k, int64_t seq) const {
    return seq <= k.seq || absDiff(seq, k.seq) > static_cast<uint64_t>(cfg_.max_seq_jump);
  }

  bool follows(const Track& k, int64_t seq, int64_t t) const {
    return absDiff(seq, k.seq) <= static_cast<uint64_t>(cfg_.max_seq_jump) && timeOk(t);
  }

  /// Candidates of an established stream that now continue its numbering within the session's time were held
  /// only because the session's time or numbering moved after they came (reordering, a time jump): admit them.
  void absorbFollowers(int s, std::vector<Admitted>& out) {
    Track& k = tracks_[s];
    for (size_t i = 0; i < k.cands.size();) {
      const Sample& l = k.cands[i].samples.back();
      if (follows(k, l.seq, l.t)) {
        Candidate o = std::move(k.cands[i]);
        k.cands.erase(k.cands.begin() + static_cast<long>(i));
        for (Sample& x : o.samples) admit(s, std::move(x), false, false, out);
        i = 0;
      } else {
        ++i;
      }
    }
  }

  void admit(int s, Sample&& x, bool restart, bool new_session, std::vector<Admitted>& out) {
    Track& k = tracks_[s];
    if (x.seq > k.seq || restart) k.seq = x.seq;
    if (!have_ref_ || x.t > ref_) ref_ = x.t;
    have_ref_ = true;
    ++k.admitted;
    ++admitted_total_;
    out.push_back(Admitted{s, std::move(x.item), restart, new_session});
    // Candidates the stream has long moved past are junk.
    for (size_t i = 0; i < k.cands.size();) {
      if (k.admitted - k.cands[i].stream_admitted_at_ext > 2 * static_cast<int64_t>(confirm_)) {
        counters_.quarantined[s] += static_cast<int64_t>(k.cands[i].samples.size());
        k.cands.erase(k.cands.begin() + static_cast<long>(i));
      } else {
        ++i;
      }
    }
  }

  void tryPromote(int s, size_t idx, std::vector<Admitted>& out) {
    Candidate& c = tracks_[s].cands[idx];
    if (c.samples.size() < confirm_) return;
    const bool consistent = timeOk(c.samples.back().t);
    const bool silent = admitted_total_ == c.admitted_at_start;  // nothing admitted anywhere meanwhile
    if (consistent || silent) {
      promote(s, idx, !consistent, out);
      return;
    }
    // An outlier among live inputs: keep only the newest confirm_ samples as evidence.
    counters_.quarantined[s] += 1;
    c.samples.erase(c.samples.begin());
  }

  void promote(int s, size_t idx, bool time_jump, std::vector<Admitted>& out) {
    Track& k = tracks_[s];
    Candidate c = std::move(k.cands[idx]);
    k.cands.erase(k.cands.begin() + static_cast<long>(idx));
    const bool restart = k.established;
    if (restart) ++counters_.restarts[s];
    // Every input went silent and this one came back at another time with another numbering: a new session. The
    // other streams' numberings are new ones too (their next samples are checked as a restart would be).
    const bool new_session = time_jump && restart && newNumbering(k, c.samples.front().seq);
    if (time_jump) {
      ++counters_.time_jumps;
      ref_ = c.samples.front().t;
    }
    if (new_session) {
      ++counters_.new_sessions;
      for (int j = 0; j < N; ++j) {
        if (j != s && tracks_[j].established) tracks_[j].established = false, tracks_[j].admitted = 0;
      }
    }
    k.established = true;
    bool first = true;
    for (Sample& x : c.samples) {
      admit(s, std::move(x), first && (restart || time_jump), first && new_session, out);
      first = false;
    }
    absorbFollowers(s, out);
    // Other streams' candidates may now be consistent with the session's time.
    for (int j = 0; j < N; ++j) {
      if (j == s) continue;
      for (size_t i = 0; i < tracks_[j].cands.size(); ++i) {
        const Candidate& o = tracks_[j].cands[i];
        if (o.samples.size() >= confirm_ && timeOk(o.samples.back().t)) {
          promote(j, i, false, out);
          break;
        }
      }
    }
  }

  InputGateConfig cfg_;
  int64_t lead_us_, lag_us_;
  size_t confirm_;
  std::array<Track, N> tracks_{};
  bool have_ref_ = false;
  int64_t ref_ = 0;  // newest admitted stamp of any stream
  int64_t admitted_total_ = 0, ext_clock_ = 0;
  InputGateCounters<N> counters_;
};

}  // namespace mocart
