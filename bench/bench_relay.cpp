// mocart-bench-relay: the latency benchmark's floor (bench/latency.sh). Subscribes one channel and republishes
// every message's bytes unchanged on another, with no decode: one hop through a process, the least any
// estimator output can cost over its input.
//   mocart-bench-relay [--from ENCODERS] [--to ENCODERS_RELAY] [--lcm-url URL] [--no-filter]
// Its socket has the kernel filter the estimator's have (mocart/bus_filter.hpp): only --from reaches it, so that the
// baseline's process is not woken by the rest of the bus, which would tax every publisher's CPU
// (bench/README.md). The hop itself is LCM's receive path unchanged: its receive thread, the pipe, the handler.
// Runs until SIGINT/SIGTERM, then prints "relayed FROM -> TO N messages" on stdout.
#include "mocart/bus_filter.hpp"
#include "mocart/channels.hpp"
#include "mocart/cli.hpp"
#include "mocart/process.hpp"

#include <CLI/CLI.hpp>

#include <cinttypes>
#include <cstdio>
#include <set>
#include <string>

namespace {

// The relay's output channel: bench-only, never read by mocart's processes (the recorder records it).
constexpr const char* kRelayChannel = "ENCODERS_RELAY";

struct Relay {
  lcm::LCM* bus = nullptr;
  std::string to;
  int64_t relayed = 0;
  // Raw handler: the received bytes go straight back out (a typed subscription would decode them).
  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& /*channel*/) {
    bus->publish(to, rbuf->data, rbuf->data_size);
    ++relayed;
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocart-bench-relay: republishes one channel's bytes unchanged on another (bench/latency.sh)"};
  std::string from = mocart::channels::kEncoders, to = kRelayChannel, url;
  app.add_option("--from", from, "channel to subscribe (an exact name)");
  app.add_option("--to", to, "channel to republish on");
  app.add_option("--lcm-url", url, "LCM URL");
  bool no_filter = false;
  app.add_flag("--no-filter", no_filter, "no kernel filter: the whole bus reaches the relay's socket");
  MOCART_PARSE(app, argc, argv);
  return mocart::guardedMain([&] {
    mocart::installStopHandler();
    auto bus = mocart::openBus(url);
    Relay relay{bus.get(), to, 0};
    const std::set<int> before = mocart::datagramSocketFds();
    bus->subscribe(from, &Relay::onMessage, &relay);
    if (!no_filter && mocart::filterNewBusSockets(before, {from}) == 0)
      std::fprintf(stderr, "mocart-bench-relay: no kernel filter attached: the whole bus reaches it\n");
    while (!mocart::stopRequested()) bus->handleTimeout(100);
    std::printf("relayed %s -> %s %" PRId64 " messages\n", from.c_str(), to.c_str(), relay.relayed);
    return static_cast<int>(mocart::kExitOk);
  });
}
