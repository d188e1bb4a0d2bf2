#include "mocart/estimator_live.hpp"

#include "mocart/bus_filter.hpp"
#include "mocart/channels.hpp"
#include "mocart/checkpoint_file.hpp"
#include "mocart/seq.hpp"

#include <spdlog/spdlog.h>
#include <mocart/estimator_ack_t.hpp>

#include <poll.h>
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <limits>
#include <set>
#include <string>
#include <vector>

namespace mocart {

namespace {
int64_t steadyNowUs() {
  using namespace std::chrono;
  return duration_cast<microseconds>(steady_clock::now().time_since_epoch()).count();
}
}  // namespace

namespace {
constexpr int kMinRecvBuf = 8 << 20;  ///< bytes asked for the estimator's input sockets
}  // namespace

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
  if (!checkpoint_.empty()) resumeFromCheckpoint();
  for (const auto& c : channels::all()) {
    if (c.role == channels::Role::kSensor) inputs_.push_back(c.name);
  }
  inputs_.push_back(channels::kLogChunk);
  // On udpm the inputs are read from sockets of the estimator's own by this thread: one wake-up per input, where
  // LCM's receive thread and its pipe take two. Only the inputs reach them (kernel filters: not the estimator's own
  // outputs, the world markers, STATUS). The gyro has a socket of its own, read lazily: at 1000 Hz it would wake the
  // estimator ten times per encoder sample, so it is read at every wake-up for another input, and waited for only
  // while a pose waits for the gyro alone (docs/processes.md, "Reading the bus"). $MOCART_BUS_LCM_RECEIVE=1 (a
  // diagnostic switch, for the benchmarks' before/after) keeps LCM's receive path.
  std::string url;
  const char* lcm_rx = std::getenv("MOCART_BUS_LCM_RECEIVE");
  const bool forced = lcm_rx && std::string(lcm_rx) == "1";
  if (const auto addr = !forced && busUrl(&bus_, url) ? udpmAddress(url) : std::nullopt) {
    openInputSockets(*addr);
  } else {
    subscribeInputs();
  }
}

void LiveEstimator::resumeFromCheckpoint() {
  bool missing = false;
  std::string error;
  const auto bytes = readCheckpointFile(checkpoint_, &missing, &error);
  if (missing) {
    spdlog::info("no checkpoint at {}: a new session", checkpoint_);
    return;
  }
  if (!bytes) {
    node_.countCheckpointError();
    spdlog::warn("checkpoint {} unreadable ({}): starting fresh", checkpoint_, error);
    return;
  }
  DecodedCheckpoint d = decodeCheckpoint(*bytes);
  if (!d.checkpoint) {
    node_.countCheckpointError();
    spdlog::warn("checkpoint {} rejected ({}): starting fresh", checkpoint_, d.error);
    return;
  }
  spdlog::info("checkpoint {} found ({}): resumed if the first input continues its session", checkpoint_,
               d.checkpoint->closed ? "closed" : "open");
  node_.armResume(std::move(*d.checkpoint));
  const std::string note = node_.takeResumeNote();
  if (!note.empty()) spdlog::info("{}", note);
}

void LiveEstimator::openInputSockets(const UdpmAddress& addr) {
  std::vector<std::string> triggers;
  for (const auto& name : inputs_) {
    if (name != channels::kGyro) triggers.push_back(name);
  }
  // The kernel buffer holds what comes while the estimator is busy (LCM's receive thread used to read ahead): at
  // least 8 MiB asked for, some seconds of a real cart's inputs.
  UdpmAddress a = addr;
  a.recv_buf_size = std::max(a.recv_buf_size, kMinRecvBuf);
  direct_ = std::make_unique<UdpmReceiver>(a, triggers);
  lazy_ = std::make_unique<UdpmReceiver>(a, std::vector<std::string>{channels::kGyro});
  if (direct_->recvBufBytes() < a.recv_buf_size) {
    spdlog::warn(
        "the kernel capped the input sockets' receive buffer at {} B ({} asked): raise it with `sysctl -w "
        "net.core.rmem_max={}`",
        direct_->recvBufBytes(), a.recv_buf_size, a.recv_buf_size);
  }
  // Each socket's handler takes only its own inputs: a large message's fragments pass every kernel filter (their
  // later fragments name no channel), and without its filter (not attached) a socket gets the whole bus.
  sink_ = [this](const BusMessage& m) {
    if (m.channel != channels::kGyro && std::find(inputs_.begin(), inputs_.end(), m.channel) != inputs_.end())
      onInput(m.channel, m.data, m.size);
  };
  lazy_sink_ = [this](const BusMessage& m) {
    if (m.channel == channels::kGyro) onInput(m.channel, m.data, m.size);
  };
  status_.set("bus_filter", direct_->filtered() && lazy_->filtered() ? 2 : 0);
  spdlog::info("reading its inputs from its own sockets on {} (receive buffers {} B{}; the gyro lazily)", addr.text,
               direct_->recvBufBytes(), direct_->filtered() ? ", kernel filters" : "");
}

void LiveEstimator::subscribeInputs() {
  const std::set<int> sockets_before = datagramSocketFds();
  for (const auto& name : inputs_) {
    // Unlimited queue: the default (30) silently drops the newest messages when full.
    subs_.push_back(bus_.subscribe(name, &LiveEstimator::onMessage, this));
    subs_.back()->setQueueCapacity(0);
  }
  // Only the inputs reach this process: the kernel drops the rest of the bus before LCM's receive thread reads it
  // (mocart/bus_filter.hpp).
  const int filtered = filterNewBusSockets(sockets_before, inputs_);
  status_.set("bus_filter", filtered);
  if (filtered > 0)
    spdlog::info("kernel filter on the bus socket: only the {} input channels reach the estimator", inputs_.size());
}

LiveEstimator::~LiveEstimator() {
  for (auto* s : subs_) bus_.unsubscribe(s);
}

void LiveEstimator::onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
  onInput(channel, rbuf->data, rbuf->data_size);
}

void LiveEstimator::onChunk(const void* data, size_t size) {
  std::string why;
  if (!chunk_.unpack(static_cast<const uint8_t*>(data), size, why)) {
    ++bad_chunks_;
    ++status_.errors();
    if (error_warnings_.allow(steadyNowUs())) spdlog::error("a log chunk on {} skipped: {}", channels::kLogChunk, why);
    return;
  }
  ++chunks_;
  for (size_t i = 0; i < chunk_.size(); ++i) {
    const chunk::Event& e = chunk_[i];
    if (e.channel != channels::kLogChunk && std::find(inputs_.begin(), inputs_.end(), e.channel) != inputs_.end())
      onInput(e.channel, e.data, e.size);
  }
}

void LiveEstimator::onInput(std::string_view channel, const void* data, size_t size) {
  if (channel == channels::kLogChunk) return onChunk(data, size);
  try {
    ++status_.in();
    const bool ok = node_.handle(channel, data, size);
    if (!ok) {
      ++status_.errors();
      auto it = undecodable_warnings_.find(channel);
      if (it == undecodable_warnings_.end())
        it = undecodable_warnings_.emplace(std::string(channel), WarnThrottle{}).first;
      if (it->second.allow(steadyNowUs()))
        spdlog::warn("undecodable message on {} ({} bytes) skipped (counted: STATUS decode_errors)", channel, size);
    }
    const std::string note = node_.takeResumeNote();
    if (!note.empty()) spdlog::info("{}", note);
    if (!checkpoint_.empty() && node_.checkpointDue()) writeCheckpoint(false);
    if (!ack_) return;
    // Lockstep playback waits for this before it sends the next sensor message.
    // The message's own utime and seq (a layout's, or a frame's held for its layout, too); seq -1: not decoded.
    estimator_ack_t ack;
    const auto* bytes = static_cast<const uint8_t*>(data);
    ack.utime = ok ? messageUtime(bytes, size) : 0;
    ack.channel = std::string(channel);
    ack.seq = ok ? messageSeq(bytes, size) : -1;
    ack.handled = node_.handled();
    bus_.publish(channels::kEstimatorAck, &ack);
  } catch (const std::exception& e) {
    ++status_.errors();
    if (error_warnings_.allow(steadyNowUs())) spdlog::error("handler error on {}: {}", channel, e.what());
  }
}

void LiveEstimator::summariseWarnings(int64_t now_us) {
  for (auto& [channel, w] : undecodable_warnings_) {
    if (const int64_t n = w.takeSummary(now_us))
      spdlog::warn("{} more undecodable message(s) on {} skipped (not shown one by one)", n, channel);
  }
  if (const int64_t n = error_warnings_.takeSummary(now_us)) spdlog::error("{} more handler error(s) (not shown)", n);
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
  for (const auto& [k, v] : node_.counters()) status_.set(k, v);
  for (const auto& [k, v] : node_.gauges()) status_.set(k, v);
  status_.set("log_chunks", chunks_);
  status_.set("log_chunks_bad", bad_chunks_);
  const EstimatorNode::Losses losses = node_.losses();
  int64_t drops = losses.drops;
  if (direct_) {
    // Datagrams the sockets could not use: malformed ones (not LCM's), and large messages that lost a fragment.
    const int64_t incomplete = direct_->assembler().incomplete() + lazy_->assembler().incomplete();
    status_.set("bus_malformed", direct_->assembler().malformed() + lazy_->assembler().malformed());
    status_.set("bus_incomplete", incomplete);
    drops += incomplete;
  }
  status_.drops() = drops;
  status_.seqGaps() = losses.seq_gaps;
}

void LiveEstimator::receiveOnce() {
  // The gyro's socket is waited on only while a pose waits for the gyro alone; otherwise it is read at every wake-up,
  // first (what a trigger's instant needs of it is then in), and at least every kLazyPollMs.
  constexpr int kLazyPollMs = 10;
  // With --ack (lockstep playback waits for each input's acknowledgement) every input is waited for.
  const bool need_gyro = ack_ || node_.estimator().waitingFor(Stream::kGyro);
  pollfd fds[2] = {{direct_->fd(), POLLIN, 0}, {lazy_->fd(), POLLIN, 0}};
  ::poll(fds, need_gyro ? 2 : 1, need_gyro ? 100 : kLazyPollMs);
  lazy_->drain(lazy_sink_);
  direct_->drain(sink_);
}

void LiveEstimator::runUntilStopped() {
  status_.setState("running");
  // The first STATUS before the first wait for input (up to 100 ms): a restarted estimator is seen again by it
  // (docs/cart.md, Restarts).
  publishCounters();
  status_.tick(true);
  while (!stopRequested()) {
    if (direct_) {
      receiveOnce();
    } else {
      bus_.handleTimeout(100);
    }
    // The counters (some 60 named values) are gathered only when STATUS is due, not after every message.
    if (status_.due()) {
      publishCounters();
      status_.tick();
      summariseWarnings(steadyNowUs());
    }
  }
  if (direct_) {
    // What reached the sockets before the stop is still processed (LCM's path loses what its queue holds).
    lazy_->drain(lazy_sink_);
    direct_->drain(sink_);
  }
  node_.flush();
  summariseWarnings(std::numeric_limits<int64_t>::max());
  if (!checkpoint_.empty() && writeCheckpoint(true)) spdlog::info("checkpoint {} closed (clean stop)", checkpoint_);
  publishCounters();
  status_.setState("stopping");
  status_.tick(true);
  spdlog::info("stopped ({})", status_.summary());
}

}  // namespace mocart
