// A client session with QTM over TCP: connect, wait for the greeting, "Version 1.25", "GetParameters 3D",
// "StreamFrames AllFrames <component>"; every received byte is handed on (to the decoder and the raw capture).
// When the server goes away it reconnects with backoff (0.2 s doubling to 5 s).
#pragma once

#include "qtm_protocol.hpp"

#include "mocart/drivers/device.hpp"

#include <string>

namespace mocart::drivers {

class QtmClientSource : public ByteSource {
 public:
  QtmClientSource(std::string host, int port, std::string component);
  ~QtmClientSource() override;
  long read(uint8_t* buf, size_t n, int timeout_ms, int64_t* recv_utime) override;
  const char* state() const override { return state_; }
  Counters counters() const override;
  std::string describe() const override;
  int64_t generation() const override { return connections_; }

 private:
  bool connectNow();
  void disconnect(const char* why);
  void send(const std::string& cmd);
  void onPacket(const QtmPacket& p);

  std::string host_, component_;
  int port_;
  int fd_ = -1;
  const char* state_ = "connecting";
  QtmPacketReader reader_;
  std::vector<QtmPacket> packets_;
  int64_t next_try_us_ = 0, backoff_us_ = 200000, reconnects_ = 0, connect_failures_ = 0, error_packets_ = 0;
  bool ever_connected_ = false;
  int64_t connections_ = 0;
};

}  // namespace mocart::drivers
