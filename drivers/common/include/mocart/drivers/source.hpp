// A driver is transport/source -> (parser) -> publisher. A source yields ready-to-publish messages; the simulated
// source is the first backend, real device backends (serial, sockets, files) implement the same interface.
#pragma once

#include "mocart/sim_events.hpp"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace mocart::drivers {

using Outgoing = SimEvent;

class Source {
 public:
  virtual ~Source() = default;
  /// Blocks until the next message is due. Returns false when the source is finished or a stop was requested.
  virtual bool next(Outgoing& out) = 0;
  virtual std::string describe() const = 0;
};

/// Replays a simulated scenario in real time times a speed factor: a message measured at utime is published at
/// start_utime + (utime - start_utime) / speed on the host clock.
class SimSource : public Source {
 public:
  /// Gives the next message in time order into its argument; false after the last.
  using NextEvent = std::function<bool(SimEvent&)>;
  /// join_late: a driver restarted mid-session: skip the messages already due (sent by the process that died, or
  /// lost while none ran, as a real device's samples are while its driver is down; counted in skipped()). Otherwise
  /// messages due before the (late) start are sent at once. Messages are asked of next_event one ahead of their
  /// time: a simulated session (SimEventStream) is made as it is published, never held whole.
  SimSource(NextEvent next_event, int64_t start_utime, double speed, std::string what, bool join_late = false);
  /// Messages already made (a file's frames, a test's).
  SimSource(std::vector<SimEvent> events, int64_t start_utime, double speed, std::string what, bool join_late = false);
  bool next(Outgoing& out) override;
  /// Messages skipped because they were due before a late join.
  int64_t skipped() const { return skipped_; }
  std::string describe() const override { return what_; }

 private:
  int64_t dueUs(const SimEvent& ev) const;

  NextEvent next_event_;
  SimEvent pending_;  ///< the next message, once started
  bool have_pending_ = false;
  int64_t start_utime_;
  bool started_ = false;
  int64_t base_ = 0;  ///< host clock (nowUtime) at the start
  double speed_;
  std::string what_;
  bool join_late_;
  int64_t skipped_ = 0;
};

}  // namespace mocart::drivers
