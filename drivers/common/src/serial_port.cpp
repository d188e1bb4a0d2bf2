#include "mocart/drivers/serial_port.hpp"

#include "mocart/process.hpp"

#include <spdlog/spdlog.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <fstream>

namespace mocart::drivers {

namespace {
speed_t speedOf(int baud) {
  switch (baud) {
    case 50: return B50;
    case 75: return B75;
    case 110: return B110;
    case 134: return B134;
    case 150: return B150;
    case 200: return B200;
    case 300: return B300;
    case 600: return B600;
    case 1200: return B1200;
    case 1800: return B1800;
    case 2400: return B2400;
    case 4800: return B4800;
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 500000: return B500000;
    case 576000: return B576000;
    case 921600: return B921600;
    case 1000000: return B1000000;
    case 1152000: return B1152000;
    case 1500000: return B1500000;
    case 2000000: return B2000000;
    case 2500000: return B2500000;
    case 3000000: return B3000000;
    case 3500000: return B3500000;
    case 4000000: return B4000000;
    default: return B0;
  }
}
}  // namespace

bool isSupportedBaud(int baud) { return speedOf(baud) != B0; }

void warnIfSlowUsbSerial(const std::string& device) {
  // FTDI adapters hold bytes for latency_timer ms (16 by default) before sending a USB packet: timestamps and
  // latency suffer. docs/devices.md has the udev rule that sets it to 1 ms.
  char real[PATH_MAX];
  if (!realpath(device.c_str(), real)) return;
  const std::string name = std::string(real).substr(std::string(real).find_last_of('/') + 1);
  std::ifstream f("/sys/bus/usb-serial/devices/" + name + "/latency_timer");
  int ms = 0;
  if (f >> ms && ms > 1) {
    spdlog::warn("{}: FTDI latency_timer is {} ms; set it to 1 ms (docs/devices.md)", device, ms);
  }
}

bool SerialPort::open(const SerialSettings& s, std::string* why) {
  close();
  const speed_t sp = speedOf(s.baud);
  if (sp == B0) {
    if (why) *why = "unsupported baud " + std::to_string(s.baud);
    return false;
  }
  const int fd = ::open(s.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    if (why) *why = s.device + ": " + std::strerror(errno);
    return false;
  }
  if (ioctl(fd, TIOCEXCL) != 0) {  // no second process may open it
    if (why) *why = s.device + ": cannot get exclusive access: " + std::strerror(errno);
    ::close(fd);
    return false;
  }
  termios t{};
  if (tcgetattr(fd, &t) != 0) {
    if (why) *why = s.device + ": not a serial port: " + std::strerror(errno);
    ::close(fd);
    return false;
  }
  cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);  // 8-N-1, no flow control
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  cfsetispeed(&t, sp);
  cfsetospeed(&t, sp);
  if (tcsetattr(fd, TCSANOW, &t) != 0) {
    if (why) *why = s.device + ": cannot configure: " + std::strerror(errno);
    ::close(fd);
    return false;
  }
  tcflush(fd, TCIFLUSH);
  fd_ = fd;
  warnIfSlowUsbSerial(s.device);
  return true;
}

void SerialPort::close() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

ssize_t SerialPort::read(uint8_t* buf, size_t n, int timeout_ms) {
  if (fd_ < 0) return -1;
  pollfd p{fd_, POLLIN, 0};
  const int r = poll(&p, 1, timeout_ms);
  if (r < 0) return errno == EINTR ? 0 : -1;
  if (r == 0) return 0;
  if (p.revents & POLLIN) {
    const ssize_t got = ::read(fd_, buf, n);
    if (got > 0) return got;
    if (got < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
    return -1;  // EOF or error: the device went away
  }
  return (p.revents & (POLLHUP | POLLERR | POLLNVAL)) ? -1 : 0;
}

bool SerialPort::writeAll(const void* data, size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EAGAIN || errno == EINTR) {
        pollfd pf{fd_, POLLOUT, 0};
        poll(&pf, 1, 100);
        continue;
      }
      return false;
    }
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

ssize_t SerialTransport::read(uint8_t* buf, size_t n, int timeout_ms, int64_t* recv_utime) {
  if (!port_.isOpen()) {
    if (!connectWhenDue(link_, timeout_ms, [&](std::string* why) { return port_.open(s_, why); })) return 0;
    if (on_open) on_open(port_);
  }
  const ssize_t got = port_.read(buf, n, timeout_ms);
  if (recv_utime) *recv_utime = nowUtime();
  if (got < 0) {
    port_.close();
    link_.lost(s_.device + ": the device went away");
    spdlog::warn("{}", link_.lastError());
    return 0;
  }
  return got;
}

}  // namespace mocart::drivers
