#include "mocart/drivers/reconnector.hpp"

#include "mocart/process.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace mocart::drivers {

const char* linkStateName(LinkState s) {
  switch (s) {
    case LinkState::kDisconnected: return "disconnected";
    case LinkState::kBackoff: return "backoff";
    case LinkState::kHandshake: return "handshake";
    case LinkState::kConnected: return "connected";
  }
  return "?";
}

Reconnector::Reconnector(BackoffPolicy p, Clock now) : p_(p), now_(std::move(now)), wait_us_(p.initial_us) {}

int64_t Reconnector::now() const { return now_ ? now_() : nowUtime(); }

bool Reconnector::due() const {
  return state_ == LinkState::kDisconnected || (state_ == LinkState::kBackoff && now() >= next_us_);
}

void Reconnector::attemptFailed(const std::string& why) {
  ++attempts_;
  ++failures_;
  last_error_ = why;
  state_ = LinkState::kBackoff;
  next_us_ = now() + wait_us_;
  wait_us_ = std::min(p_.max_us, static_cast<int64_t>(std::llround(static_cast<double>(wait_us_) * p_.factor)));
}

void Reconnector::connected(bool handshake) {
  ++attempts_;
  ++connections_;
  state_ = handshake ? LinkState::kHandshake : LinkState::kConnected;
  wait_us_ = p_.initial_us;
}

void Reconnector::handshakeDone() {
  if (state_ == LinkState::kHandshake) state_ = LinkState::kConnected;
}

void Reconnector::lost(const std::string& why) {
  last_error_ = why;
  state_ = LinkState::kBackoff;
  next_us_ = now() + wait_us_;
}

std::string Reconnector::statusState() const {
  switch (state_) {
    case LinkState::kConnected: return "running";
    case LinkState::kHandshake: return "handshake";
    default: break;
  }
  std::string s = connections_ > 0 ? "reconnecting" : "opening";
  if (!last_error_.empty()) s += ": " + last_error_;
  return s;
}

bool connectWhenDue(Reconnector& link, int timeout_ms, const std::function<bool(std::string* why)>& connect,
                    bool handshake) {
  if (link.isConnected()) return true;
  if (!link.due()) {
    sleepUntil(std::min(link.nextAttemptUtime(), nowUtime() + static_cast<int64_t>(timeout_ms) * 1000));
    return false;
  }
  std::string why;
  if (!connect(&why)) {
    if (why != link.lastError()) spdlog::warn("cannot open {} (retrying)", why);
    link.attemptFailed(why);
    return false;
  }
  link.connected(handshake);
  return true;
}

}  // namespace mocart::drivers
