// Serial ports with termios: raw 8-N-1 at a configured baud, exclusive open, reads with a timeout, and a
// transport that reopens a port that disappeared (USB unplugged) with exponential backoff.
#pragma once

#include "mocart/drivers/reconnector.hpp"

#include <sys/types.h>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

namespace mocart::drivers {

/// Baud rates termios can set here (50 ... 4000000). Others are a configuration error.
bool isSupportedBaud(int baud);
/// Warns if the device is an FTDI USB adapter whose latency timer is above 1 ms.
void warnIfSlowUsbSerial(const std::string& device);

struct SerialSettings {
  std::string device;  ///< e.g. /dev/mocart-gyro (a udev symlink)
  int baud = 115200;
};

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort() { close(); }
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  /// Opens raw 8-N-1, exclusive (TIOCEXCL). Returns false with a reason.
  bool open(const SerialSettings& s, std::string* why);
  void close();
  bool isOpen() const { return fd_ >= 0; }
  /// >0: bytes read; 0: nothing within the timeout; -1: the port went away (hang-up, error).
  ssize_t read(uint8_t* buf, size_t n, int timeout_ms);
  bool writeAll(const void* data, size_t n);

 private:
  int fd_ = -1;
};

/// A serial port that is always being kept open: it reopens after the device disappears, waiting 0.1 s, 0.2 s,
/// ... up to 2 s between attempts (Reconnector). A failed open is logged (each new reason once) and shown in STATUS.
class SerialTransport {
 public:
  explicit SerialTransport(SerialSettings s, Reconnector::Clock now = {})
      : s_(std::move(s)), link_(BackoffPolicy{100000, 2000000, 2.0}, std::move(now)) {}
  /// Called after every successful open (e.g. to send the device its mode command).
  std::function<void(SerialPort&)> on_open;
  /// Reads what is there (at most timeout_ms); recv_utime is set to the host time of the read.
  ssize_t read(uint8_t* buf, size_t n, int timeout_ms, int64_t* recv_utime);
  const Reconnector& link() const { return link_; }
  const SerialSettings& settings() const { return s_; }

 private:
  SerialSettings s_;
  SerialPort port_;
  Reconnector link_;
};

}  // namespace mocart::drivers
