// mocart-playback's logic, apart from the bus where it can be: which events to publish (Plan: channel filter and
// time window), when (Pacer: speed factor or as fast as possible), and, in lockstep, which acknowledgement each
// sensor message waits for (AckWaiter: the channel and the sequence number mocart::messageSeq reads). run() joins
// them on a bus.
#pragma once

#include "mocart/logio.hpp"

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <optional>
#include <regex>
#include <string>

namespace mocart {
class StatusReporter;
}

namespace mocart::tools::playback {

struct Options {
  std::string channels = ".*";  ///< only channels matching this regex
  std::string exclude;          ///< skip channels matching this regex; "" with lockstep: the estimator's outputs
  double speed = 1.0;           ///< speed factor (2: twice real time)
  bool fast = false;            ///< no timing at all
  double start_s = 0.0;         ///< start this long after the log's first event, s
  double end_s = -1.0;          ///< stop this long after the log's first event, s (< 0: the end)
  bool lockstep = false;        ///< wait for ESTIMATOR_ACK after each sensor message
  double ack_timeout_s = 2.0;   ///< longest wait for one acknowledgement, s
};

/// Which events of a log to publish.
class Plan {
 public:
  enum class Step { kPublish, kBeforeStart, kFiltered, kStop };
  /// mocart::ConfigError if a regex is not one.
  explicit Plan(const Options& opt);
  /// The next event's fate (events come in log order; times are relative to the first event of the log).
  Step step(const LogEvent& ev);
  /// The exclude regex in force (with lockstep and no --exclude: mocart::channels::regexOf(Role::kEstimate)).
  const std::string& exclude() const { return exclude_; }

 private:
  std::regex inc_, exc_;
  std::string exclude_;
  double start_s_, end_s_;
  int64_t first_us_ = INT64_MIN;
};

/// When to publish: the first published event at once, every later one at its log time's distance / speed.
class Pacer {
 public:
  Pacer(double speed, bool fast) : speed_(speed), fast_(fast) {}
  /// The host-clock time (us) the event stamped log_us is due at, given the host clock now_us; nullopt: at once.
  std::optional<int64_t> due(int64_t log_us, int64_t now_us);

 private:
  double speed_;
  bool fast_;
  int64_t wall0_ = 0, log0_ = 0;
  bool started_ = false;
};

/// The acknowledgement a lockstep playback waits for: ESTIMATOR_ACK naming the channel and sequence number.
class AckWaiter {
 public:
  /// Whether ev needs an acknowledgement (a sensor channel whose message carries a sequence number); if so, waits
  /// for that one from now on.
  bool expect(const LogEvent& ev);
  /// One ESTIMATOR_ACK's bytes (through the wire check; a damaged one is counted in bad()). The awaited one names
  /// the channel and the sequence number; the estimator's answer to a message it could not decode names the channel
  /// and seq -1 (EstimatorNode::lastInput): that one answers too, and is counted in undecodable().
  void onAck(const uint8_t* data, size_t size);
  bool satisfied() const { return got_; }
  int64_t bad() const { return bad_; }
  int64_t undecodable() const { return undecodable_; }
  const std::string& channel() const { return channel_; }
  int64_t seq() const { return seq_; }

 private:
  std::string channel_;
  int64_t seq_ = -1;
  bool got_ = true;
  int64_t bad_ = 0, undecodable_ = 0;
};

struct Stats {
  int64_t published = 0, filtered = 0, ack_timeouts = 0, bad_acks = 0;
  int64_t undecodable = 0;  ///< sensor messages the estimator acknowledged as undecodable
  std::string damage;       ///< the log's damage report
};

/// Publishes the log's events that plan (made from opt) lets through onto bus, paced as opt says, until the end, the
/// window's end or a stop request. status (optional) gets the counters once a second.
Stats run(lcm::LCM& bus, LogReader& reader, Plan& plan, const Options& opt, StatusReporter* status = nullptr);

}  // namespace mocart::tools::playback
