// mocart-protocol-stats' work: the paper's protocol (straight 20 m walks, rectangles both ways) over many simulated
// sessions in-process (core only: no bus, no logs), and the error statistics of each method.
#pragma once

#include "mocart/analysis/metrics.hpp"
#include "mocart/config.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mocart::tools {

struct ProtocolStatsOptions {
  int straight = 100;             ///< straight 20 m walks
  int loops = 50;                 ///< rectangles per direction (CW and CCW)
  uint64_t straight_seed = 5000;  ///< first seed of the straight walks
  uint64_t loop_seed = 7000;      ///< first seed of the loops (CCW: + 100000)
};

/// Per statistic (with the paper's value in its name): the values of every session.
using ProtocolStats = std::vector<std::pair<std::string, std::vector<double>>>;

ProtocolStats protocolStats(const SessionConfig& session, const ProtocolStatsOptions& o);
/// One line per statistic: name, n, mean, s.d.
std::string formatProtocolStats(const ProtocolStats& s);

}  // namespace mocart::tools
