// A driver's or a simulation's mocap messages (MOCAP_LAYOUT when due, then MOCAP_POINTS: compact_markers.hpp) read
// back in tests: the points messages decoded, or the frames with their layouts' labels.
#pragma once

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/sim_events.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace mocart::test {

/// The MOCAP_POINTS messages among the events, decoded (a malformed one fails the test).
inline std::vector<mocap_points_t> mocapPoints(const std::vector<SimEvent>& events) {
  std::vector<mocap_points_t> out;
  for (const SimEvent& e : events) {
    if (e.channel != channels::kMocapPoints) continue;
    auto m = decode<mocap_points_t>(e.bytes.data(), e.bytes.size());
    if (!m) ADD_FAILURE() << "a malformed MOCAP_POINTS message";
    if (m) out.push_back(std::move(*m));
  }
  return out;
}

/// Every mocap frame of the events (either form), with its layout's labels and ids, in order.
inline std::vector<StampedMocap> mocapFrames(const std::vector<SimEvent>& events) {
  compact::MarkerChannel in(channels::kMocap);
  std::vector<StampedMocap> out;
  for (const SimEvent& e : events) {
    if (!in.feedMocap(e.channel, e.bytes.data(), e.bytes.size(), [&](const StampedMocap& f) { out.push_back(f); }))
      ADD_FAILURE() << "a mocap message that does not read on " << e.channel;
  }
  return out;
}

}  // namespace mocart::test
