// The consistent chain of a numbered stream: which of a channel's messages, in log order, are the stream and which
// are junk (a corrupt or absurd sequence number, a stale or duplicated copy, a stamp or a counter that cannot follow
// its neighbours). Pure: it sees only the numbers each message carries (its seq, its stamp, the log's receive time,
// up to kChainCounters numbers of its own such as a frame number or a wheel count) and never a clock. Every tool that
// reads a log asks it (mocart-loginfo, mocart-offline's report and smoothing pass, and through session_log
// mocart-export, mocart-eval and mocart-calibrate), so they agree on what is junk (docs/tools.md, "Damaged logs").
//
// A message *links* to an earlier one (classify) when
//   - its seq is above it: by 1 a *plain* link, by more a *gap* whose missing messages fit in the time between the
//     two (at most max_rate_hz of it, plus gap_slack): 10^18 "missing" messages are a corrupt number;
//   - its stamp is at most stamp_back_us behind and moved with the receive time: the two differ by at most
//     max_offset_jump_us (a stale copy received now carries a stamp from then);
//   - every counter follows: changes by at most max_rate_per_s of that time + slack, and rises if it must (a NaN
//     counter, unknown, is not compared).
// The chain starts with `confirm` plain links in a row. A message that links to the chain's last message joins it once
// a plain link follows it (of two that could, the one whose stamp moved most like the receive time and whose counters
// moved least: a copy of the next message with its stamp or a count a little off loses to the message), after a gap
// once `confirm` plain links follow (a seq that jumps and does not continue is junk, not a loss; so is a pair of copies
// that happen to follow each other). A run of `confirm` plain links that does not link to the chain, with no message of
// the chain among it, is a new numbering the chain continues from: a restart (seq back), a renumbering (seq far ahead)
// or a time jump (stamps or counters moved). Everything the chain moves past without taking is junk. A message waits
// for its verdict until then, at most max_pending messages of the channel; finish() decides the rest (what still waits
// is junk, except that a channel whose chain never started keeps its longest run).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

namespace mocart::io {

inline constexpr int kChainCounters = 3;

/// A number the messages carry beside their seq (a mocap frame number, a cumulative wheel count, a position).
struct ChainCounter {
  bool rising = false;        ///< must rise by at least 1 from message to message (a frame number)
  double max_rate_per_s = 0;  ///< changes by at most this per second of time between two messages
  double slack = 0;           ///< plus this
};

struct ChainConfig {
  int64_t stamp_back_us = 100'000;  ///< a stamp may be this much behind its predecessor's (clock-map steps)
  /// The stamp and the receive time move alike to this (latency jitter, a recorder's batches, an estimator's
  /// reorder wait; a whole-session output written at once moves its stamps only)
  int64_t max_offset_jump_us = 1'000'000;
  double max_rate_hz = 100'000;  ///< missing messages per second of the time between, at most
  int64_t gap_slack = 1000;      ///< plus this many
  int confirm = 4;               ///< plain links in a row that start the chain, follow a gap or a new numbering
  size_t max_pending = 1024;     ///< messages waiting for a verdict, at most (the oldest are junk then)
  int counters = 0;              ///< how many of counter[] the messages carry
  std::array<ChainCounter, kChainCounters> counter{};
};

/// One message as the chain sees it.
struct ChainItem {
  int64_t seq = 0;
  int64_t stamp_us = 0;  ///< its own time (utime)
  int64_t recv_us = 0;   ///< when the log received it (the event's timestamp)
  std::array<double, kChainCounters> v{};
};

/// How b follows a (b later in the log).
enum class Link : uint8_t {
  kPlain,    ///< seq + 1, stamp and counters follow
  kGap,      ///< seq + more, the missing messages fit in the time; stamp and counters follow
  kSeqBack,  ///< seq not above a's (a duplicate, a stale copy, a restart)
  kSeqJump,  ///< seq above by more than the time allows (a corrupt number, a renumbering)
  kStamp,    ///< seq follows, the stamp does not
  kCounter,  ///< seq and stamp follow, a counter does not
};
Link classify(const ChainConfig& c, const ChainItem& a, const ChainItem& b);
inline bool linked(Link l) { return l == Link::kPlain || l == Link::kGap; }

/// A count and the times of its first and last (receive times, us). Saturating: it never overflows.
struct Tally {
  int64_t n = 0;
  int64_t first_us = 0, last_us = 0;
  void add(int64_t t_us);
  void add(const Tally& o);
};

/// Why a message is not in the chain.
enum class Junk : uint8_t { kSeq, kStamp, kCounter };
inline constexpr int kJunkKinds = 3;
/// "seq", "stamp", "counter".
const char* junkName(Junk j);

struct ChainStats {
  int64_t good = 0;
  std::array<Tally, kJunkKinds> junk{};  ///< by Junk
  int64_t gaps = 0;                      ///< gaps in the chain
  int64_t lost = 0;                      ///< messages missing in them (each plausible; the sum saturates)
  int64_t seq_back = 0;                  ///< new numberings the chain continued from: seq went back
  int64_t seq_jumps = 0;                 ///< seq far ahead (losses unknown)
  int64_t time_jumps = 0;                ///< seq followed, stamps or counters did not
  bool started = false;                  ///< the chain has a first message
  ChainItem first, last;                 ///< the chain's first and last message
  int64_t junkTotal() const;
  Tally junkAll() const;  ///< every kind together
};

class StreamChain {
 public:
  StreamChain() : StreamChain(ChainConfig{}) {}
  explicit StreamChain(ChainConfig c);
  /// The channel's next message in log order.
  void push(const ChainItem& m);
  /// The channel's end: what still waits is decided.
  void finish();
  /// Messages pushed so far.
  size_t size() const { return verdict_.size(); }
  /// Message k (in push order) is in the chain; false while it waits (always decided after finish()).
  bool good(size_t k) const { return k < verdict_.size() && verdict_[k] == kGood; }
  const ChainStats& stats() const { return stats_; }
  const ChainConfig& config() const { return cfg_; }

 private:
  static constexpr uint8_t kWaiting = 0, kGood = 1, kJunkVerdict = 2;
  static constexpr int64_t kHead = -1, kNone = -2;
  struct Entry {
    ChainItem m;
    int64_t k = 0;          // push index
    int64_t apred = kNone;  // anchored: its predecessor toward the chain (kHead: the chain's last message)
    int64_t rpred = kNone;  // its predecessor in a run of plain links (kNone: it starts one)
    int run = 1;            // messages in that run, itself included
    int arun = 0;           // anchored: messages since the last gap toward the chain, itself included
    double rough = 0;       // anchored: how far its step from apred is from a smooth one (roughness)
  };
  double roughness(const ChainItem& a, const ChainItem& b) const;
  void offer(Entry e);
  /// Takes the chain ending at entry `last` (through apred if anchored, else rpred) into the chain; what waited
  /// before it is junk, what came after it is offered again.
  void acceptUpTo(int64_t last, bool anchored);
  void count(const ChainItem& prev, const ChainItem& m);
  void junk(const Entry& e, const ChainItem* prev);
  void evictOldest();
  const Entry* at(int64_t k) const;

  ChainConfig cfg_;
  ChainStats stats_;
  std::vector<uint8_t> verdict_;
  std::deque<Entry> pending_;  // every message after the chain's last, in push order (contiguous indices)
  bool has_head_ = false;
  ChainItem head_;
  int head_arun_ = 0;  // plain links since the last gap, up to the chain's last message
};

}  // namespace mocart::io
