// Shared by the tools' unit tests: a temporary folder, simulated logs written by mocart-simlog's library function,
// and reading a log back.
#pragma once

#include "mocart/logio.hpp"
#include "mocart/sim_events.hpp"
#include "mocart/tools/simlog.hpp"

#include <cstdlib>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace mocart::test {

/// The project's shared data folder: reference-only files are read from there, never copied (its MANIFEST.md).
/// $MOCART_SHARED_DATA when set, else ../shared/data beside the checkout; "" if that is absent (the tests that need it
/// GTEST_SKIP). A MOCART_SHARED_DATA without MANIFEST.md throws (the test fails: a wrong path is not a skip). The same
/// rule as tests/integration/lib.sh's SHARED_DATA.
inline std::string sharedDataDir() {
  if (const char* env = std::getenv("MOCART_SHARED_DATA"); env && *env) {
    if (!std::filesystem::exists(std::string(env) + "/MANIFEST.md"))
      throw std::runtime_error(std::string("MOCART_SHARED_DATA=") + env + " has no MANIFEST.md");
    return env;
  }
  const std::string beside = MOCART_SOURCE_DIR "/../shared/data";
  return std::filesystem::exists(beside + "/MANIFEST.md") ? beside : "";
}

class TempDir {
 public:
  TempDir() {
    char name[] = "/tmp/mocart_tools_XXXXXX";
    path_ = mkdtemp(name);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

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
