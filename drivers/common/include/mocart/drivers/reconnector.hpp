// The one reconnect/backoff component of the device sources (serial ports, the QTM client, Linux counter devices):
// the link's state, when to try again (exponential backoff with a cap), counters and the last error. It does no
// I/O: the source tries to connect when due() and reports what happened; the clock is passed in (tests use a fake).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace mocart::drivers {

enum class LinkState {
  kDisconnected,  ///< not connected, an attempt is due now (the start)
  kBackoff,       ///< an attempt failed or the link was lost: waiting until nextAttemptUtime()
  kHandshake,     ///< connected, the protocol's handshake is under way (QTM)
  kConnected,     ///< connected and streaming
};
const char* linkStateName(LinkState s);  ///< "disconnected", "backoff", "handshake", "connected"

struct BackoffPolicy {
  int64_t initial_us = 100000;  ///< wait after the first failure (and after a lost link)
  int64_t max_us = 2000000;     ///< the cap
  double factor = 2.0;          ///< growth per consecutive failure
};

class Reconnector {
 public:
  using Clock = std::function<int64_t()>;
  /// now: the host clock (nowUtime) unless a test passes another.
  explicit Reconnector(BackoffPolicy p, Clock now = {});

  /// Not connected and the wait (if any) is over: try to connect now.
  bool due() const;
  int64_t nextAttemptUtime() const { return next_us_; }
  /// The attempt failed (why: the reason, e.g. "/dev/ttyUSB0: No such file or directory"): wait, then grow the wait.
  void attemptFailed(const std::string& why);
  /// The attempt succeeded: connected (or in the handshake first); the wait starts from initial_us again.
  void connected(bool handshake = false);
  /// The handshake finished: streaming.
  void handshakeDone();
  /// The link went away (why: the reason): wait initial_us (or the current wait), then reconnect.
  void lost(const std::string& why);

  LinkState state() const { return state_; }
  bool isConnected() const { return state_ == LinkState::kConnected || state_ == LinkState::kHandshake; }
  /// STATUS state: "opening" (never connected yet), "handshake", "running", "reconnecting"; while not connected,
  /// followed by ": <last error>" if there is one, so STATUS says why.
  std::string statusState() const;
  int64_t attempts() const { return attempts_; }                                  ///< connection attempts
  int64_t failures() const { return failures_; }                                  ///< failed attempts
  int64_t connections() const { return connections_; }                            ///< successful attempts
  int64_t reconnects() const { return connections_ > 0 ? connections_ - 1 : 0; }  ///< connections after the first
  const std::string& lastError() const { return last_error_; }

 private:
  int64_t now() const;
  BackoffPolicy p_;
  Clock now_;
  LinkState state_ = LinkState::kDisconnected;
  int64_t next_us_ = 0, wait_us_, attempts_ = 0, failures_ = 0, connections_ = 0;
  std::string last_error_;
};

/// A device source's connect step (serial ports, QTM, counter devices): if link is connected, true. Else, if an
/// attempt is due, connect(&why) is called and its outcome recorded (a new reason is logged once, "cannot open
/// <why> (retrying)"); handshake: a success starts in the handshake. If no attempt is due yet, sleeps until it is (at
/// most timeout_ms). Returns whether the link is connected now.
bool connectWhenDue(Reconnector& link, int timeout_ms, const std::function<bool(std::string* why)>& connect,
                    bool handshake = false);

}  // namespace mocart::drivers
