// mocart-upgrade's logic: a log with the marker channels of before the compact forms (MOCAP, MARKERS_WORLD,
// MARKERS_WORLD_SMOOTHED: every label in every frame) rewritten with today's (MOCAP_POINTS + MOCAP_LAYOUT, and so on:
// lcmtypes/README.md, "Compact marker channels"), every other event copied as it is. Each frame keeps its log time,
// seq, frame number, stamps, labels and ids; positions are rounded to the compact form's micrometre and residuals to
// its 50 um steps (the only change), a layout goes before the first frame, on every change and once a second.
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace mocart {
class LogReader;
class LogWriter;
}  // namespace mocart

namespace mocart::tools::upgrade {

struct Stats {
  int64_t events = 0;                          ///< events read
  int64_t copied = 0;                          ///< events copied as they were
  std::map<std::string, int64_t> upgraded;     ///< per old channel: frames rewritten
  std::map<std::string, int64_t> layouts;      ///< per new layout channel: layouts written
  std::map<std::string, int64_t> undecodable;  ///< per old channel: messages that did not decode, copied as they were
  int64_t out_of_range = 0;                    ///< positions beyond int32 micrometres of the cart, written as not seen
  std::string damage;                          ///< the input's damage report ("" if none)
};

/// Reads every event of in and writes out (which it closes).
Stats run(LogReader& in, LogWriter& out);

}  // namespace mocart::tools::upgrade
