// Clock agreement over the bus (docs/processes.md, Health and clocks): a process pings the reference (the host of
// mocart-record, which answers every CLOCK_PING at once with a CLOCK_PONG) about once a second and keeps the
// minimum-latency estimate of its clock's offset (core's MinRttClockOffset). The pinger has its own LCM instance and
// thread, so it works in processes that never call lcm.handle() (the drivers); StatusReporter starts one.
#pragma once

#include "mocart/core/clock_offset.hpp"

#include <lcm/lcm-cpp.hpp>
#include <mocart/clock_ping_t.hpp>
#include <mocart/clock_pong_t.hpp>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace mocart {

struct ClockEstimate {
  int64_t offset_us = 0;  ///< this host's clock minus the reference's (0 until samples > 0)
  int64_t rtt_us = 0;     ///< the round trip of the sample the offset comes from
  int64_t samples = 0;    ///< answered pings so far
  int64_t pings = 0;      ///< pings sent so far
};

/// The reference's answer to a ping, stamped t2 (received) and t3 (now): what mocart-record publishes.
clock_pong_t answerPing(const clock_ping_t& ping, int64_t t2, int64_t t3, const std::string& reference_host,
                        int32_t reference_pid);

class ClockPinger {
 public:
  /// Opens its own bus on url (openBus) and starts pinging every interval_us as process@host (this pid).
  ClockPinger(const std::string& url, std::string process, std::string host, int64_t interval_us = 1000000,
              size_t window = 16);
  ~ClockPinger();
  ClockPinger(const ClockPinger&) = delete;
  ClockPinger& operator=(const ClockPinger&) = delete;
  ClockEstimate estimate() const;
  /// Sockets given the kernel filter that passes only CLOCK_PONG (1 normally; 0 if it could not be attached: the
  /// pinger still works, LCM's receive thread then reads every bus message and drops the others).
  int filteredSockets() const { return filtered_; }

 private:
  void run();
  void onPong(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  std::unique_ptr<lcm::LCM> bus_;
  std::string process_, host_;
  int32_t pid_;
  int64_t interval_us_;
  int64_t nonce_ = 0, pings_ = 0;
  int filtered_ = 0;
  mutable std::mutex m_;
  MinRttClockOffset est_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace mocart
