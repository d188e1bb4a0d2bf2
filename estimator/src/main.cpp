// mocart-estimator: subscribes to ENCODERS, GYRO, MOCAP; publishes CART_POSE_* and MARKERS_WORLD (docs/estimator.md).
#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <mocart/estimator_ack_t.hpp>

namespace {

class Handler {
 public:
  Handler(lcm::LCM* bus, mocart::EstimatorNode* node, mocart::StatusReporter* status, bool ack)
      : bus_(bus), node_(node), status_(status), ack_(ack) {}
  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    // No exception may escape into the LCM C library.
    try {
      ++status_->in();
      if (!node_->handle(channel, rbuf->data, rbuf->data_size)) {
        ++status_->errors();
        spdlog::warn("undecodable message on {} ({} bytes) skipped", channel, rbuf->data_size);
      }
      if (!ack_) return;
      // Lockstep playback waits for this before it sends the next sensor message.
      mocart::estimator_ack_t ack;
      const auto [utime, seq] = node_->lastInput();
      ack.utime = utime;
      ack.channel = channel;
      ack.seq = seq;
      ack.handled = node_->handled();
      bus_->publish(mocart::channels::kEstimatorAck, &ack);
    } catch (const std::exception& e) {
      ++status_->errors();
      spdlog::error("handler error on {}: {}", channel, e.what());
    }
  }

 private:
  lcm::LCM* bus_;
  mocart::EstimatorNode* node_;
  mocart::StatusReporter* status_;
  bool ack_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocart estimator: the paper's three localization methods at once, live on the bus"};
  std::string config_path, lcm_url;
  bool ack = false;
  app.add_flag("--ack", ack, "publish ESTIMATOR_ACK after every input (needed by mocart-playback --lockstep)");
  app.add_option("--config", config_path, "session config (YAML), see docs/config.md")->check(CLI::ExistingFile);
  app.add_option("--lcm-url", lcm_url, "LCM URL (default $LCM_DEFAULT_URL or LCM's default)");
  CLI11_PARSE(app, argc, argv);

  mocart::setupLogging("mocart-estimator");
  mocart::installStopHandler();
  return mocart::guardedMain([&] {
    const mocart::SessionConfig cfg = mocart::loadSessionConfig(config_path);
    auto bus = mocart::openBus(lcm_url.empty() ? cfg.lcm_url : lcm_url);
    mocart::StatusReporter status(bus.get(), "mocart-estimator");
    mocart::EstimatorNode node(cfg.estimator, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
      bus->publish(ch, b.data(), static_cast<unsigned>(b.size()));
      ++status.out();
    });
    Handler handler(bus.get(), &node, &status, ack);
    for (const char* ch : {mocart::channels::kEncoders, mocart::channels::kGyro, mocart::channels::kMocap}) {
      // Unlimited queue: the default (30) silently drops the newest messages when full.
      bus->subscribe(ch, &Handler::onMessage, &handler)->setQueueCapacity(0);
    }
    spdlog::info("running (markers placed with the {} method)", mocart::methodName(cfg.estimator.markers_method));
    status.setState("running");
    auto publishCounters = [&] {
      int64_t drops = 0, gaps = 0, bad = 0;
      for (const auto& [k, v] : node.counters()) {
        status.set(k, v);
        if (k.rfind("out_of_order_dropped_", 0) == 0 || k == "duplicates") drops += v;
        if (k.rfind("seq_gaps_", 0) == 0) gaps += v;
        if (k == "bad_values") bad += v;
      }
      status.drops() = drops;
      status.seqGaps() = gaps;
      status.set("bad_values", bad);
    };
    while (!mocart::stopRequested()) {
      bus->handleTimeout(100);
      publishCounters();
      status.tick();
    }
    node.flush();
    publishCounters();
    status.setState("stopping");
    status.tick(true);
    spdlog::info("stopped ({})", status.summary());
    return 0;
  });
}
