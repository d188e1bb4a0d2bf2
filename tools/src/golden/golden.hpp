// The golden regression: a fingerprint of everything a fixed set of simulated sessions produces (every input and
// every output message, hashed byte for byte, and each method's final pose in full precision). The committed
// fingerprint (tests/golden/fingerprint.txt) is compared exactly; a change of any number shows up as a diff that
// the commit must explain (docs/contributing.md).
#pragma once

#include "mocart/config.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace mocart::golden {

struct Session {
  std::string scenario;
  uint64_t seed = 1;
};

/// The main job's sessions (the live rectangle, the paper's protocol) and one of every other named scenario.
std::vector<Session> defaultSessions();

/// One session simulated (mocart-simlog's events) and run through EstimatorNode (mocart-offline's path): its
/// fingerprint lines, one per channel (count, FNV-1a 64 of channel, utime and bytes in order), one per method's final
/// pose and one with the non-zero estimator counters.
std::vector<std::string> fingerprint(const Session& s, const SessionConfig& cfg);

/// Every session's lines, sessions in parallel on `threads` threads, in session order.
std::string fingerprintAll(const std::vector<Session>& sessions, const SessionConfig& cfg, int threads);

/// The lines of `expected` and `actual` that differ (as a unified-style list of -/+ lines); empty if equal.
std::string compare(const std::string& expected, const std::string& actual);

}  // namespace mocart::golden
