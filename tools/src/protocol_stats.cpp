// mocart-protocol-stats: the paper's protocol over many simulated sessions, in-process (core only, no bus, no logs),
// to see where the simulation's error models put the paper's methods (docs/simulation.md; protocol/protocol_stats.hpp).
// The main job runs the protocol through logs and mocart-offline instead; both use the same core.
#include "protocol_stats.hpp"

#include "mocart/cli.hpp"

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"mocart-protocol-stats: the paper's protocol over many simulated sessions, in-process"};
  mocart::tools::ProtocolStatsOptions o;
  std::string config_path;
  app.add_option("--straight", o.straight, "straight 20 m walks");
  app.add_option("--loops", o.loops, "rectangles per direction (CW and CCW)");
  app.add_option("--straight-seed", o.straight_seed, "first seed of the straight walks");
  app.add_option("--loop-seed", o.loop_seed, "first seed of the loops (CCW use seed + 100000)");
  app.add_option("--config", config_path, "session config (error models, estimator)")->check(CLI::ExistingFile);
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-protocol-stats");
  return mocart::guardedMain([&] {
    const auto stats = mocart::tools::protocolStats(mocart::loadSessionConfig(config_path), o);
    std::fputs(mocart::tools::formatProtocolStats(stats).c_str(), stdout);
    return mocart::kExitOk;
  });
}
