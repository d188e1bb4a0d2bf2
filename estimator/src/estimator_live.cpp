#include "mocart/estimator_live.hpp"

#include "mocart/bus_filter.hpp"
#include "mocart/channels.hpp"
#include "mocart/checkpoint_file.hpp"

#include <spdlog/spdlog.h>
#include <mocart/estimator_ack_t.hpp>

#include <set>
#include <string>
#include <vector>

namespace mocart {

LiveEstimator::LiveEstimator(lcm::LCM& bus, const EstimatorConfig& cfg, bool ack, std::string checkpoint)
    : bus_(bus),
      status_(&bus, "mocart-estimator"),
      node_(cfg,
            [this](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
              bus_.publish(ch, b.data(), static_cast<unsigned>(b.size()));
              ++status_.out();
            }),
      ack_(ack),
      checkpoint_(std::move(checkpoint)) {
  if (!checkpoint_.empty()) {
    bool missing = false;
    std::string error;
    const auto bytes = readCheckpointFile(checkpoint_, &missing, &error);
    if (missing) {
      spdlog::info("no checkpoint at {}: a new session", checkpoint_);
    } else if (!bytes) {
      node_.countCheckpointError();
      spdlog::warn("checkpoint {} unreadable ({}): starting fresh", checkpoint_, error);
    } else {
      DecodedCheckpoint d = decodeCheckpoint(*bytes);
      if (!d.checkpoint) {
        node_.countCheckpointError();
        spdlog::warn("checkpoint {} rejected ({}): starting fresh", checkpoint_, d.error);
      } else {
        spdlog::info("checkpoint {} found ({}): resumed if the first input continues its session", checkpoint_,
                     d.checkpoint->closed ? "closed" : "open");
        node_.armResume(std::move(*d.checkpoint));
        const std::string note = node_.takeResumeNote();
        if (!note.empty()) spdlog::info("{}", note);
      }
    }
  }
  const std::set<int> sockets_before = datagramSocketFds();
  std::vector<std::string> inputs;
  for (const auto& c : channels::all()) {
    if (c.role != channels::Role::kSensor) continue;
    // Unlimited queue: the default (30) silently drops the newest messages when full.
    subs_.push_back(bus_.subscribe(c.name, &LiveEstimator::onMessage, this));
    subs_.back()->setQueueCapacity(0);
    inputs.push_back(c.name);
  }
  // Only the inputs reach this process: the kernel drops the rest of the bus (the estimator's own outputs, the
  // world markers, STATUS) before LCM's receive thread reads it (mocart/bus_filter.hpp).
  const int filtered = filterNewBusSockets(sockets_before, inputs);
  status_.set("bus_filter", filtered);
  if (filtered > 0)
    spdlog::info("kernel filter on the bus socket: only the {} input channels reach the estimator", inputs.size());
}

LiveEstimator::~LiveEstimator() {
  for (auto* s : subs_) bus_.unsubscribe(s);
}

void LiveEstimator::onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  try {
    ++status_.in();
    if (!node_.handle(channel, rbuf->data, rbuf->data_size)) {
      ++status_.errors();
      spdlog::warn("undecodable message on {} ({} bytes) skipped", channel, rbuf->data_size);
    }
    const std::string note = node_.takeResumeNote();
    if (!note.empty()) spdlog::info("{}", note);
    if (!checkpoint_.empty() && node_.checkpointDue()) writeCheckpoint(false);
    if (!ack_) return;
    // Lockstep playback waits for this before it sends the next sensor message.
    estimator_ack_t ack;
    const auto [utime, seq] = node_.lastInput();
    ack.utime = utime;
    ack.channel = channel;
    ack.seq = seq;
    ack.handled = node_.handled();
    bus_.publish(channels::kEstimatorAck, &ack);
  } catch (const std::exception& e) {
    ++status_.errors();
    spdlog::error("handler error on {}: {}", channel, e.what());
  }
}

bool LiveEstimator::writeCheckpoint(bool closed) {
  Checkpoint c = node_.checkpoint();
  c.closed = closed;
  std::string error;
  node_.markCheckpointed();
  if (!writeCheckpointFile(checkpoint_, encodeCheckpoint(c), &error)) {
    node_.countCheckpointError();
    spdlog::error("checkpoint not written: {}", error);
    return false;
  }
  node_.countCheckpointWritten();
  return true;
}

void LiveEstimator::publishCounters() {
  int64_t drops = 0, gaps = 0, bad = 0;
  for (const auto& [k, v] : node_.counters()) {
    status_.set(k, v);
    if (k.rfind("out_of_order_dropped_", 0) == 0 || k == "duplicates") drops += v;
    if (k.rfind("seq_gaps_", 0) == 0) gaps += v;
    if (k == "bad_values") bad += v;
  }
  for (const auto& [k, v] : node_.gauges()) status_.set(k, v);
  status_.drops() = drops;
  status_.seqGaps() = gaps;
  status_.set("bad_values", bad);
}

void LiveEstimator::runUntilStopped() {
  status_.setState("running");
  while (!stopRequested()) {
    bus_.handleTimeout(100);
    // The counters (some 60 named values) are gathered only when STATUS is due, not after every message.
    if (status_.due()) {
      publishCounters();
      status_.tick();
    }
  }
  node_.flush();
  if (!checkpoint_.empty() && writeCheckpoint(true)) spdlog::info("checkpoint {} closed (clean stop)", checkpoint_);
  publishCounters();
  status_.setState("stopping");
  status_.tick(true);
  spdlog::info("stopped ({})", status_.summary());
}

}  // namespace mocart
