// mocart-reparse's work: the raw captures (RAW_GYRO, RAW_ENCODERS, RAW_MOCAP) of a log re-parsed with the drivers'
// decoders, as configured, into the sensor messages they give (identical to the live ones with the live
// configuration: the decoders are deterministic).
#pragma once

#include "mocart/config.hpp"
#include "mocart/logio.hpp"

#include <cstdint>
#include <string>

namespace mocart::tools {

struct ReparseCounts {
  int64_t raws = 0;     ///< raw captures read
  int64_t written = 0;  ///< sensor messages written
  int64_t bad = 0;      ///< raw messages that do not decode (skipped)
};

/// Reads every RAW_* message of r, writes the decoded sensor messages to w at the raw message's log time. An empty
/// raw message (a reconnection) restarts its decoder's stream.
ReparseCounts reparse(const SessionConfig& cfg, LogReader& r, LogWriter& w);

}  // namespace mocart::tools
