// The simulated session as bus messages: what the drivers publish in --sim mode and mocart-simlog writes to a log.
// Both use this one function, so a simulated log and a live simulated session carry identical bytes.
#pragma once

#include "mocart/core/sim/scenario.hpp"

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

/// Every message of the selected sensors in time order. kSimTruth adds GROUND_TRUTH and, every simulated second,
/// SESSION_INFO. At equal instants the order is SESSION_INFO, GROUND_TRUTH, GYRO, ENCODERS, MOCAP.
/// on_progress, if given, is called as the work goes on with the fraction done (0..1; each sensor's samples, then
/// the time ordering, weighted by their typical share of the time): for mocart-simlog's progress line.
std::vector<SimEvent> simEvents(const sim::Scenario& sc, unsigned sensors, double speed_factor,
                                const std::function<void(double fraction)>& on_progress = {});

/// The same messages in the same order, one at a time, each made as it is due (a merge of the sensors' streams,
/// sim::Scenario::*Stream): memory stays flat however long the session (mocart-simlog's hour). The event passed to
/// `sink` is reused after it returns. on_progress as above (the simulated time done over the duration).
void forEachSimEvent(const sim::Scenario& sc, unsigned sensors, double speed_factor,
                     const std::function<void(const SimEvent& event)>& sink,
                     const std::function<void(double fraction)>& on_progress = {});

}  // namespace mocart
