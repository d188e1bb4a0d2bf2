// What every mocart process shares: stop signals, the host clock, the bus URL, 1 Hz STATUS, logging set-up.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

namespace mocart {

/// Installs SIGINT/SIGTERM handlers that set a flag (and nothing else).
void installStopHandler();
bool stopRequested();
/// For tests and tools that stop themselves.
void requestStop();

/// The host clock for stamps, us since the Unix epoch: CLOCK_MONOTONIC plus an epoch offset taken from the wall
/// clock at the first call and then slewed toward it at most 500 ppm. Never goes backward, whatever the wall clock
/// does (a step of the wall clock is absorbed at 500 ppm). Receive times, pacing and timeouts use this clock.
int64_t nowUtime();
/// The wall clock (CLOCK_REALTIME), us since the Unix epoch: where real wall time is meant (the time of a STATUS
/// report, a session start time shared by several processes). It can step.
int64_t wallUtime();
/// CLOCK_MONOTONIC in us (arbitrary origin).
int64_t monotonicUtime();
/// Sleep until the host clock (nowUtime) reaches utime, waking early if a stop is requested. Returns false if stopped.
bool sleepUntil(int64_t utime);
/// Sleep until the wall clock (wallUtime) reaches utime (a start time given to several processes).
bool sleepUntilWall(int64_t utime);

/// The bus: URL from the option, else $LCM_DEFAULT_URL, else LCM's default. Throws if LCM cannot start.
std::unique_ptr<lcm::LCM> openBus(const std::string& url);

/// Every mocart program's exit codes (docs/tools.md, Exit codes).
enum ExitCode : int {
  kExitOk = 0,      ///< done, and the verdict (if the program gives one) is good
  kExitFailed = 1,  ///< ran, and the verdict is bad (a difference, a lost message, a failed check) or a runtime error
  kExitUsage = 2,   ///< bad command line or bad configuration: nothing was done
  kExitInput = 3,   ///< an input is missing, unreadable or not what was expected (InputError)
};

/// An input (a log, a data file, a device) is missing, unreadable or not what the program needs: exit code 3.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Runs a process's body and maps what it throws to an exit code: ConfigError -> kExitUsage, InputError ->
/// kExitInput, any other exception -> kExitFailed; each is reported on stderr first.
int guardedMain(const std::function<int()>& body);

/// spdlog set-up for a process: name, level from $MOCART_LOG_LEVEL (info by default).
void setupLogging(const std::string& process_name);

/// Publishes mocart.status_t on STATUS at most once per second.
class StatusReporter {
 public:
  StatusReporter(lcm::LCM* bus, std::string process);
  /// Named counters appear in the message; the five standard ones are set with the setters.
  void set(const std::string& name, int64_t value) { counters_[name] = value; }
  int64_t& in() { return in_; }
  int64_t& out() { return out_; }
  int64_t& errors() { return errors_; }
  int64_t& drops() { return drops_; }
  int64_t& seqGaps() { return gaps_; }
  void setState(std::string s) { state_ = std::move(s); }
  /// Publish if a second has passed since the last one (or if force).
  void tick(bool force = false);
  std::string summary() const;

 private:
  lcm::LCM* bus_;
  std::string process_, host_, state_ = "starting";
  int64_t start_us_, last_us_ = 0;
  int64_t in_ = 0, out_ = 0, errors_ = 0, drops_ = 0, gaps_ = 0;
  std::map<std::string, int64_t> counters_;
};

}  // namespace mocart
