// The simulated session as bus messages: what the drivers publish in --sim mode and mocart-simlog writes to a log.
// Both use this one function, so a simulated log and a live simulated session carry identical bytes.
#pragma once

#include "mocart/core/sim/scenario.hpp"

#include <cstdint>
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
std::vector<SimEvent> simEvents(const sim::Scenario& sc, unsigned sensors, double speed_factor);

}  // namespace mocart
