// mocart-estimator's logic: the EstimatorNode on the bus. Receives the sensor channels (on udpm from a socket of its
// own, read by the handling thread: mocart/udpm_receiver.hpp; on other providers through LCM's subscriptions, with
// unlimited queues), hands every message to the node, publishes its outputs, optionally an ESTIMATOR_ACK per input (for
// lockstep playback), and keeps STATUS counters. No exception escapes into the LCM C library.
#pragma once

#include "mocart/estimator_node.hpp"
#include "mocart/log_chunk.hpp"
#include "mocart/process.hpp"
#include "mocart/udpm_receiver.hpp"
#include "mocart/warn_throttle.hpp"

#include <lcm/lcm-cpp.hpp>

#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace mocart {

class LiveEstimator {
 public:
  /// ack: publish ESTIMATOR_ACK (channel and seq of the input, handled count) after every input.
  /// checkpoint: the checkpoint file (empty: nothing persisted). One found at start is resumed if the first input
  /// continues its session; the state is written there every estimator.checkpoint_interval_s of input time and,
  /// marked closed, at a clean stop.
  LiveEstimator(lcm::LCM& bus, const EstimatorConfig& cfg, bool ack, std::string checkpoint = {});
  ~LiveEstimator();
  LiveEstimator(const LiveEstimator&) = delete;
  LiveEstimator& operator=(const LiveEstimator&) = delete;
  /// Handles the bus until a stop is requested, then processes everything still held; STATUS once a second.
  void runUntilStopped();
  /// One bus message, as the subscription delivers it.
  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  /// One input message, from whichever receive path. A log chunk (LOG_CHUNK: stock lcm-logplayer replaying a
  /// mocart log) is each of the inputs it holds, in its order.
  void onInput(std::string_view channel, const void* data, size_t size);
  /// True if the inputs are read from the estimator's own udpm socket (not LCM's receive thread).
  bool directReceive() const { return direct_ != nullptr; }
  /// The node's counters into STATUS (drops, seq gaps and bad values summed).
  void publishCounters();
  const EstimatorNode& node() const { return node_; }
  /// Writes the checkpoint now (closed: the session ended cleanly). False if it could not be written (logged, counted).
  bool writeCheckpoint(bool closed);
  StatusReporter& status() { return status_; }

 private:
  lcm::LCM& bus_;
  StatusReporter status_;
  EstimatorNode node_;
  bool ack_;
  std::string checkpoint_;
  std::vector<lcm::Subscription*> subs_;
  /// Per input channel: its undecodable messages, and the handler's errors, each warned about at a bounded rate
  /// (every one is counted in STATUS).
  std::map<std::string, WarnThrottle, std::less<>> undecodable_warnings_;
  WarnThrottle error_warnings_;
  /// The summary lines of the throttled warnings that are due.
  void summariseWarnings(int64_t now_us);
  /// One wait on the udpm sockets, then what they hold read.
  void receiveOnce();
  /// The construction's steps: the checkpoint armed (if one is given and valid), then the inputs read from sockets
  /// of the estimator's own (udpm) or through LCM's subscriptions.
  void resumeFromCheckpoint();
  void openInputSockets(const UdpmAddress& addr);
  void subscribeInputs();
  std::unique_ptr<UdpmReceiver> direct_;  ///< on udpm: the encoders' and mocap's socket (else the subscriptions)
  std::unique_ptr<UdpmReceiver> lazy_;    ///< on udpm: the gyro's socket, read lazily
  std::vector<std::string> inputs_;       ///< the sensors' channels, and LOG_CHUNK
  BusSink sink_, lazy_sink_;
  void onChunk(const void* data, size_t size);
  chunk::Unpacker chunk_;
  int64_t chunks_ = 0, bad_chunks_ = 0;
};

}  // namespace mocart
