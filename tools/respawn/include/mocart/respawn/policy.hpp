// mocart-respawn's decisions and its records, without processes or clocks (docs/cart.md, "Restarts"): what to do
// when the child exits (respawn at once, pass its status on, or hold it back as a crash loop), and the one-line
// records of each exit and spawn that the drill reads back to time a restart. Pure: the standard library only
// (seam-checked); the caller gives the times.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>

namespace mocart::respawn {

/// The exit status mocart-respawn ends with when it holds a crash-looping child back. supervisord lists it among the
/// program's expected exit codes, so it does not start the respawner again; mocart-cart shows it as "held back".
/// 125, as s6's ./finish uses to say "permanent failure, do not restart".
constexpr int kExitHeldBack = 125;

/// The cart file's `restart` (docs/cart.md): respawn after any exit, after any exit but 0, or never.
enum class Restart { kAlways, kUnexpected, kNever };
/// "always", "unexpected", "never"; nullopt for anything else.
std::optional<Restart> parseRestart(const std::string& s);

/// How a child ended (waitpid's status, decoded by the caller).
struct ChildExit {
  int64_t pid = 0;
  bool signaled = false;
  int code = 0;    ///< the exit code, when not signaled
  int signal = 0;  ///< the signal that ended it, when signaled
};
/// The status a shell reports for it: the exit code, or 128 + the signal. mocart-respawn exits with it when it does
/// not respawn (a stop, restart `never`, or an expected exit 0).
int shellStatus(const ChildExit& e);
/// "SIGKILL" for 9 (Linux's numbers), "SIG<n>" for one without a name here.
std::string signalName(int signal);

/// More than this is a crash loop: `exits` exits within `window_s` seconds hold the child back.
struct CrashLoop {
  int exits = 5;
  double window_s = 10.0;
};

enum class Action {
  kRespawn,   ///< start the program again, now
  kExit,      ///< do not: end with the child's status (restart policy says so)
  kHoldBack,  ///< do not: a crash loop; end with kExitHeldBack
};

/// What to do at each exit of the child. Every exit that would be respawned counts toward the crash loop; one that
/// brings the count within the window to CrashLoop::exits holds the child back instead.
class Policy {
 public:
  Policy(Restart restart, CrashLoop limit);
  /// mono_us: when the exit was seen, on a monotonic clock (us, any origin).
  Action onExit(const ChildExit& e, int64_t mono_us);
  /// The exits counted in the window at the last onExit, and the seconds from the first of them to the last.
  int exitsInWindow() const { return static_cast<int>(exits_.size()); }
  double windowSpanS() const;
  const CrashLoop& limit() const { return limit_; }

 private:
  Restart restart_;
  CrashLoop limit_;
  std::deque<int64_t> exits_;
};

/// Wall-clock us since the Unix epoch as ISO 8601 in UTC to the microsecond: "2026-12-15T03:15:02.123456Z".
std::string isoUtc(int64_t utime);

/// One record of mocart-respawn's log: a line "respawn: <what> <ISO UTC time> utime=<us> key=value ... [-- words]",
/// written with one write() so that it never interleaves with the child's output in the same log.
/// what: "exit" (pid, code= or signal= and name=, up_s), "spawn" (pid, start: 1 for the first), "held-back" (exits,
/// span_s, limit, window_s), "stop" (signal, name, pid: the signal forwarded to the child).
struct Record {
  std::string what;
  int64_t utime = 0;
  std::map<std::string, std::string> fields;  ///< the key=value words (utime included)
};
std::string formatExit(int64_t utime, const ChildExit& e, double up_s);
std::string formatSpawn(int64_t utime, int64_t pid, int64_t start);
std::string formatHeldBack(int64_t utime, const Policy& p);
std::string formatStop(int64_t utime, int signal, int64_t pid);
/// The record in a line of the log (other lines, the child's own output, give nullopt).
std::optional<Record> parseRecord(const std::string& line);
/// The words mocart-cart shows for a held-back process: "held back: crash loop (5 exits in 10 s)".
std::string heldBackText(const CrashLoop& limit);

}  // namespace mocart::respawn
