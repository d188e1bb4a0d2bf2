// The golden regression: a fingerprint of everything a fixed set of simulated sessions produces (every input and
// every output message, hashed byte for byte, and each method's final pose in full precision). The committed
// fingerprint (tests/golden/fingerprint.txt) is compared exactly; a change of any number shows up as a diff that
// the commit must explain (docs/contributing.md).
#pragma once

#include "mocart/config.hpp"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace mocart::golden {

/// FNV-1a 64 of bytes.
struct Fnv64 {
  uint64_t h = 1469598103934665603ull;
  void add(const void* p, size_t n) {
    const auto* b = static_cast<const uint8_t*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
  void add(int64_t v) { add(&v, sizeof v); }
};

/// One channel's fingerprint: message count and the hash of channel, utime and bytes of every message in order.
struct ChannelPrint {
  int64_t count = 0;
  Fnv64 hash;
  void add(const std::string& channel, int64_t utime, const std::vector<uint8_t>& bytes) {
    ++count;
    hash.add(channel.data(), channel.size());
    hash.add(utime);
    hash.add(bytes.data(), bytes.size());
  }
  /// "n=<count> fnv64=<16 hex digits>"
  std::string text() const;
};

struct Session {
  std::string scenario;
  uint64_t seed = 1;
};

/// The main job's sessions (the live rectangle, the paper's protocol) and one of every other named scenario.
std::vector<Session> defaultSessions();

/// What one session gives: the exact fingerprint lines and the human-readable values.
struct Print {
  /// One per channel (count, FNV-1a 64 of channel, utime and bytes in order), one per method's final pose and one
  /// with the non-zero estimator counters.
  std::vector<std::string> lines;
  /// One CSV row per method (kValuesHeader): its valid poses against the simulated truth at the same instants
  /// (position error; along the path, from distance_m, for a straight-paths-only method), the last pose's error
  /// and heading error, its distance and the truth's, rounded to what a reader compares. The hashes say that
  /// something moved; these say by how much.
  std::vector<std::string> values;
};

/// The values file's header row.
inline constexpr const char* kValuesHeader =
    "scenario,seed,method,poses,valid,rms_m,max_m,end_m,end_heading_deg,distance_m,truth_distance_m";

/// One session simulated (mocart-simlog's events) and run through EstimatorNode (mocart-offline's path).
Print fingerprint(const Session& s, const SessionConfig& cfg);

/// Every session's lines and values, sessions in parallel on `threads` threads, in session order.
struct PrintText {
  std::string lines, values;
};
PrintText fingerprintAll(const std::vector<Session>& sessions, const SessionConfig& cfg, int threads,
                         const std::function<void(int done, int total)>& on_progress = {});

/// The values that differ between two values files, as a table: the row key, the column, committed, now and the
/// change. Empty if every row is equal.
std::string compareValues(const std::string& expected, const std::string& actual);

/// The lines of `expected` and `actual` that differ (as a unified-style list of -/+ lines); empty if equal.
std::string compare(const std::string& expected, const std::string& actual);

/// A golden program's verdict: writes text to `write` (if given); without `check` prints it (if not written) and
/// returns kExitOk; else compares it with the file `check` and returns kExitOk if equal, kExitFailed (the diff on
/// stdout) if not. Throws InputError if `check` cannot be read.
int writeOrCheck(const std::string& text, const std::string& check, const std::string& write);

/// The same for the values file `path`: written when `write`, else compared with it (the changed values on stdout).
int writeOrCheckValues(const std::string& values, const std::string& path, bool write);

}  // namespace mocart::golden
