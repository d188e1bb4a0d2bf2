// The simulated session as bus messages: what the drivers publish in --sim mode and mocart-simlog writes to a log.
// Both use this one function, so a simulated log and a live simulated session carry identical bytes.
#pragma once

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/sim/scenario.hpp"

#include <mocart/session_info_t.hpp>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace mocart {

enum SimSensor : unsigned { kSimEncoders = 1, kSimGyro = 2, kSimMocap = 4, kSimTruth = 8, kSimAll = 15 };

struct SimEvent {
  int64_t utime = 0;
  std::string channel;
  std::vector<uint8_t> bytes;
};

/// The session's messages one at a time, in time order, each made when it is asked for: a merge of the sensors'
/// streams (sim::Scenario::*Stream), so memory stays flat however long the session (a driver's hour at real rates,
/// mocart-simlog's log). At equal instants the order is SESSION_INFO, GROUND_TRUTH, GYRO, ENCODERS, MOCAP. The
/// scenario must outlive the stream.
class SimEventStream {
 public:
  /// kSimTruth adds GROUND_TRUTH and, every simulated second, SESSION_INFO (which carries speed_factor). A mocap frame
  /// is MOCAP_POINTS, after MOCAP_LAYOUT when one is due (compact_markers.hpp).
  SimEventStream(const sim::Scenario& sc, unsigned sensors, double speed_factor);
  /// The next message into ev (its buffers reused); false after the last.
  bool next(SimEvent& ev);
  /// The simulated time of the last message given, over the session's duration (0..1).
  double fraction() const;

 private:
  static constexpr int kRanks = 5;  // SESSION_INFO, GROUND_TRUTH, GYRO, ENCODERS, MOCAP
  void pull(int rank);

  const sim::Scenario& sc_;
  unsigned sensors_;
  session_info_t info_;
  int64_t info_s_ = 0, info_last_ = 0;
  sim::Scenario::TruthStream truth_;
  sim::Scenario::GyroStream gyro_;
  sim::Scenario::EncoderStream enc_;
  sim::Scenario::MocapStream mocap_;
  sim::TruthSample truth_s_;
  GyroSample gyro_s_;
  EncoderSample enc_s_;
  MocapFrame mocap_f_;
  compact::MarkerChannelWriter mocap_out_{channels::kMocap};  // MOCAP_LAYOUT when due, then MOCAP_POINTS
  bool have_points_ = false;                                  // a frame's points after its layout: the next message
  SimEvent points_;
  bool have_[kRanks] = {false, false, false, false, false};
  int64_t due_[kRanks] = {0, 0, 0, 0, 0};
  int64_t last_us_ = 0;
};

/// Every message of the selected sensors in time order (SimEventStream's, all at once: for short sessions and tests).
/// kSimTruth adds GROUND_TRUTH and, every simulated second, SESSION_INFO. At equal instants the order is SESSION_INFO,
/// GROUND_TRUTH, GYRO, ENCODERS, MOCAP. on_progress, if given, is called as the work goes on with the fraction done
/// (0..1: the simulated time done over the duration).
std::vector<SimEvent> simEvents(const sim::Scenario& sc, unsigned sensors, double speed_factor,
                                const std::function<void(double fraction)>& on_progress = {});

/// SimEventStream's messages passed to `sink` one at a time (the event is reused after it returns; mocart-simlog's
/// log). on_progress as above.
void forEachSimEvent(const sim::Scenario& sc, unsigned sensors, double speed_factor,
                     const std::function<void(const SimEvent& event)>& sink,
                     const std::function<void(double fraction)>& on_progress = {});

}  // namespace mocart
