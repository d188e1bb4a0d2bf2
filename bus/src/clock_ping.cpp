#include "mocart/clock_ping.hpp"

#include "mocart/bus_filter.hpp"
#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <set>

namespace mocart {

clock_pong_t answerPing(const clock_ping_t& ping, int64_t t2, int64_t t3, const std::string& reference_host,
                        int32_t reference_pid) {
  clock_pong_t p;
  p.utime = t3;
  p.ping_utime = ping.utime;
  p.recv_utime = t2;
  p.nonce = ping.nonce;
  p.process = ping.process;
  p.host = ping.host;
  p.pid = ping.pid;
  p.reference_host = reference_host;
  p.reference_pid = reference_pid;
  return p;
}

ClockPinger::ClockPinger(const std::string& url, std::string process, std::string host, int64_t interval_us,
                         size_t window)
    : bus_(openBus(url)),
      process_(std::move(process)),
      host_(std::move(host)),
      pid_(static_cast<int32_t>(getpid())),
      interval_us_(interval_us),
      est_(window) {
  // LCM's udpm provider opens its receive socket at the first subscription: the datagram sockets that appear
  // then are this instance's (the process's other buses subscribed long before).
  const std::set<int> before = datagramSocketFds();
  bus_->subscribe(channels::kClockPong, &ClockPinger::onPong, this);
  if (!std::getenv("MOCART_CLOCK_PING_NOFILTER")) filtered_ = filterNewBusSockets(before, {channels::kClockPong});
  if (filtered_ == 0) spdlog::debug("clock pinger: no kernel filter on its socket (it reads the whole bus)");
  thread_ = std::thread([this] { run(); });
}

ClockPinger::~ClockPinger() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

ClockEstimate ClockPinger::estimate() const {
  std::lock_guard<std::mutex> lock(m_);
  return {est_.offsetUs(), est_.rttUs(), est_.samples(), pings_};
}

void ClockPinger::run() {
  int64_t next = nowUtime();
  while (!stop_.load()) {
    if (nowUtime() >= next) {
      clock_ping_t p;
      {
        std::lock_guard<std::mutex> lock(m_);
        p.nonce = ++nonce_;
        ++pings_;
      }
      p.process = process_;
      p.host = host_;
      p.pid = pid_;
      p.utime = nowUtime();  // t1, as late as possible
      bus_->publish(channels::kClockPing, &p);
      next += interval_us_;
      if (next < nowUtime()) next = nowUtime() + interval_us_;  // a stall: no burst of pings after it
    }
    // Wait for a pong or the next ping, at most 200 ms (how long a stop waits): not 20 wake-ups a second.
    bus_->handleTimeout(static_cast<int>(std::clamp<int64_t>((next - nowUtime()) / 1000, 1, 200)));
  }
}

void ClockPinger::onPong(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  const int64_t t4 = nowUtime();
  const auto m = decode<clock_pong_t>(rbuf->data, rbuf->data_size);
  if (!m || m->pid != pid_ || m->host != host_ || m->process != process_) return;  // another requester's answer
  std::lock_guard<std::mutex> lock(m_);
  if (m->nonce < 1 || m->nonce > nonce_ || m->nonce < nonce_ - 16) return;  // not one of our recent requests
  est_.add({m->ping_utime, m->recv_utime, m->utime, t4});
}

}  // namespace mocart
