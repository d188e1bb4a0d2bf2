// What an estimation method is to the estimator: an object fed the checked inputs in time order that appends the
// poses it produced. A method's row in the registry (registry.hpp) says how to make it; the estimator makes one
// object per row that has a factory and knows nothing else about it.
#pragma once

#include "mocart/core/registry.hpp"
#include "mocart/core/state_bytes.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mocart {

using NamedCounters = std::vector<std::pair<std::string, int64_t>>;

class EstimationMethod {
 public:
  virtual ~EstimationMethod() = default;
  /// Encoder counts that passed the estimator's checks. rebase: the counts jumped (a restart or an unflagged reset)
  /// and the method must continue from e without using the increment across the jump.
  virtual void encoders(const EncoderSample& e, bool rebase, std::vector<CartPose>& poses) {
    (void)e, (void)rebase, (void)poses;
  }
  /// A gyro sample within the physical limits. False if the method could not use it (counted as a bad value).
  virtual bool gyro(const GyroSample& g) { return (void)g, true; }
  /// A mocap frame; markers with absurd positions are already marked not visible.
  virtual void mocap(const MocapFrame& f, std::vector<CartPose>& poses) { (void)f, (void)poses; }
  /// Any other input (a sensor added to the registry after the paper's three), in time order.
  virtual void input(const EstimatorInput& in, std::vector<CartPose>& poses) { (void)in, (void)poses; }
  /// The session is over and its whole record is in view (offline, at the end of a log; the live estimator never
  /// calls it): append the poses computed with every input before and after each instant (a smoother's), on the
  /// method rows that name them. Called once, after every input.
  virtual void finish(std::vector<CartPose>& poses) { (void)poses; }
  /// The method's own counters for STATUS and reports, appended by name.
  virtual void counters(NamedCounters& out) const { (void)out; }
  /// The method's current state for STATUS (values that go up and down, e.g. the stance foot, the gyro bias), appended
  /// by name. Live state, not counts: not in reports nor in the golden fingerprint's counters.
  virtual void gauges(NamedCounters& out) const { (void)out; }
  /// The method's resumable state for a checkpoint (checkpoint.hpp): everything it needs to continue the session
  /// after the estimator restarts (pose, filter state, last encoder sample), not the offline smoother's history.
  virtual void saveState(StateWriter& w) const { (void)w; }
  /// Continue from saveState's bytes after a restart: the next inputs follow a gap (those missed while the estimator
  /// was down). False if the bytes do not fit; the estimator then starts fresh.
  virtual bool restoreState(StateReader& r) { return (void)r, true; }
};

}  // namespace mocart
