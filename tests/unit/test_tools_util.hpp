// Shared by the tools' unit tests: a temporary folder, simulated logs written by mocart-simlog's library function,
// and reading a log back.
#pragma once

#include "mocart/logio.hpp"
#include "mocart/sim_events.hpp"
#include "mocart/tools/simlog.hpp"
#include "test_paths.hpp"

#include <map>
#include <string>
#include <vector>

namespace mocart::test {

/// The events of a simulated session, as mocart-simlog writes them.
inline std::vector<SimEvent> simulated(const std::string& scenario, uint64_t seed) {
  const tools::simlog::Request r{scenario, seed, 1700000000000000, ""};
  const SessionConfig session = loadSessionConfig("");
  return simEvents(sim::Scenario(scenarioFor(r.scenario, session), r.seed, r.start_utime), kSimAll, 1.0);
}

inline void writeLog(const std::string& path, const std::vector<SimEvent>& events) {
  LogWriter w(path);
  for (const auto& e : events) w.write(e.utime, e.channel, e.bytes);
  w.close();
}

inline std::vector<LogEvent> readLog(const std::string& path) {
  std::vector<LogEvent> out;
  LogReader r(path);
  LogEvent ev;
  while (r.next(ev)) out.push_back(ev);
  return out;
}

inline std::map<std::string, int64_t> countPerChannel(const std::vector<SimEvent>& events) {
  std::map<std::string, int64_t> n;
  for (const auto& e : events) ++n[e.channel];
  return n;
}

}  // namespace mocart::test
