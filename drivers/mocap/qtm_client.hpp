// A client session with QTM over TCP: connect, wait for the greeting, "Version 1.25", "GetParameters 3D",
// "StreamFrames AllFrames <component>"; every received byte is handed on (to the decoder and the raw capture).
// When the server goes away it reconnects with backoff (Reconnector: 0.2 s doubling to 5 s).
#pragma once

#include "qtm_protocol.hpp"

#include "mocart/drivers/device.hpp"
#include "mocart/drivers/reconnector.hpp"

#include <string>

namespace mocart::drivers {

class QtmClientSource : public ByteSource {
 public:
  QtmClientSource(std::string host, int port, std::string component, Reconnector::Clock now = {});
  ~QtmClientSource() override;
  long read(uint8_t* buf, size_t n, int timeout_ms, int64_t* recv_utime) override;
  std::string state() const override { return link_.statusState(); }
  Counters counters() const override;
  std::string describe() const override;
  int64_t generation() const override { return link_.connections(); }

 private:
  bool connectNow(std::string* why);
  void disconnect(const std::string& why);
  void send(const std::string& cmd);
  void onPacket(const QtmPacket& p);

  std::string host_, component_;
  int port_;
  int fd_ = -1;
  Reconnector link_;
  QtmPacketReader reader_;
  std::vector<QtmPacket> packets_;
  int64_t error_packets_ = 0;
};

}  // namespace mocart::drivers
