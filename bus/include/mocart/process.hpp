// What every mocart process shares: stop signals, the host clock, the bus URL, 1 Hz STATUS, logging set-up.
#pragma once

#include "mocart/errors.hpp"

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
/// Test and diagnostic hook: $MOCART_CLOCK_SKEW_US (an integer, read once) is added to it, and so to nowUtime(),
/// which follows it: the process behaves as if its host's clock were that far ahead
/// (tests/integration/clock_offset.sh).
int64_t wallUtime();
/// $MOCART_CLOCK_SKEW_US, 0 without it.
int64_t clockSkewUs();
/// CLOCK_MONOTONIC in us (arbitrary origin).
int64_t monotonicUtime();
/// Sleep until the host clock (nowUtime) reaches utime, waking early if a stop is requested. Returns false if stopped.
bool sleepUntil(int64_t utime);
/// Sleep until the wall clock (wallUtime) reaches utime (a start time given to several processes).
bool sleepUntilWall(int64_t utime);

/// The bus: URL from the option, else $LCM_DEFAULT_URL, else LCM's default. Throws if LCM cannot start.
/// The URL is remembered for the bus (busUrl), so that StatusReporter's clock pinger can open its own on it.
std::unique_ptr<lcm::LCM> openBus(const std::string& url);
/// The URL a bus made by openBus was opened with (as given: "" is $LCM_DEFAULT_URL or LCM's default); false for a
/// bus openBus did not make.
bool busUrl(const lcm::LCM* bus, std::string& url);

/// Runs a process's body and maps what it throws to an exit code: ConfigError -> kExitUsage, InputError ->
/// kExitInput, any other exception -> kExitFailed; each is reported on stderr first.
int guardedMain(const std::function<int()>& body);

/// This process's CPU time (getrusage RUSAGE_SELF: every thread, LCM's own included) against the wall time since it
/// started (the first static initialisation of mocart_bus, on CLOCK_MONOTONIC).
struct CpuUsage {
  int64_t user_us = 0, sys_us = 0, wall_us = 0;
  /// (user + sys) / wall in % of one core; 0 for a zero wall time.
  double percentOfOneCore() const;
};
CpuUsage cpuUsage();
/// The one format of the line every long-running process (drivers, estimator, recorder) logs at a clean exit, which
/// bench/live_cpu.sh reads: "cpu: user 1.234 s, sys 0.567 s, wall 100.000 s, 1.80 % of one core".
std::string formatCpuUsage(const CpuUsage& u);
/// Logs formatCpuUsage(cpuUsage()) at info level (a process's last line).
void logCpuUsage();

/// spdlog set-up for a process: name, level from $MOCART_LOG_LEVEL (info by default).
void setupLogging(const std::string& process_name);

class ClockPinger;

/// $MOCART_PROCESS_NAME if set, else the program name without "mocart-" ("mocart-estimator" -> "estimator").
std::string processName(const std::string& program);
/// Counts this start in $MOCART_STATE_DIR/<name>.starts (read, +1, written to a temporary file and renamed) and
/// returns the starts before this one (the restarts); 0, and nothing written, without $MOCART_STATE_DIR. A file that
/// cannot be read counts as none; one that cannot be written is reported (spdlog) and the count still returned.
int64_t countStart(const std::string& name);
/// countStart's halves: the starts counted so far (0 without $MOCART_STATE_DIR or a readable file), and writing a
/// count (nothing without the variable; a file that cannot be written is reported).
int64_t startsSoFar(const std::string& name);
void writeStarts(const std::string& name, int64_t starts);

/// Publishes mocart.status_t on STATUS_<NAME> (channels::statusChannel(processName(program))) at most once per
/// second, with the counters every process has: restarts (the starts so far; this one is counted once its first STATUS
/// is out), started_utime, and the clock agreement
/// (clock_offset_us, clock_rtt_us, clock_samples, clock_pings) from a ClockPinger started after the first STATUS on a
/// bus made by openBus (not on memq://, whose instances never meet; not with $MOCART_CLOCK_PING=0, a diagnostic
/// switch). The first STATUS of a restarted process (restarts > 0) says "restarted", whatever the state set
/// (docs/processes.md, Health and clocks).
class StatusReporter {
 public:
  StatusReporter(lcm::LCM* bus, std::string process);
  ~StatusReporter();
  /// This process is the clock reference (mocart-record): no pinger; clock_reference = 1, offset 0.
  void setClockReference() { clock_reference_ = true; }
  const std::string& channel() const { return channel_; }
  int64_t restarts() const { return restarts_; }
  /// Named counters appear in the message; the five standard ones are set with the setters.
  void set(const std::string& name, int64_t value) { counters_[name] = value; }
  int64_t& in() { return in_; }
  int64_t& out() { return out_; }
  int64_t& errors() { return errors_; }
  int64_t& drops() { return drops_; }
  int64_t& seqGaps() { return gaps_; }
  void setState(std::string s) { state_ = std::move(s); }
  /// A second has passed since the last STATUS (tick() would publish): gather costly counters only then.
  bool due() const;
  /// Publish if a second has passed since the last one (or if force).
  void tick(bool force = false);
  std::string summary() const;

 private:
  void startPinger();
  lcm::LCM* bus_;
  std::string process_, host_, state_ = "starting", name_, channel_;
  int64_t start_us_, last_us_ = 0, started_utime_ = 0, restarts_ = 0, published_ = 0;
  bool clock_reference_ = false, pinger_tried_ = false;
  std::unique_ptr<ClockPinger> pinger_;
  int64_t in_ = 0, out_ = 0, errors_ = 0, drops_ = 0, gaps_ = 0;
  std::map<std::string, int64_t> counters_;
};

}  // namespace mocart
