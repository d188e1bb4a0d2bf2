#include "qtm_client.hpp"

#include "mocart/process.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>

namespace mocart::drivers {

QtmClientSource::QtmClientSource(std::string host, int port, std::string component, Reconnector::Clock now)
    : host_(std::move(host)),
      component_(std::move(component)),
      port_(port),
      link_(BackoffPolicy{200000, 5000000, 2.0}, std::move(now)) {}

QtmClientSource::~QtmClientSource() {
  if (fd_ >= 0) {
    send("StreamFrames Stop");
    ::close(fd_);
  }
}

std::string QtmClientSource::describe() const { return host_ + ":" + std::to_string(port_) + " qtm " + component_; }

Counters QtmClientSource::counters() const {
  return {
      {"reconnects", link_.reconnects()}, {"connect_failures", link_.failures()}, {"server_errors", error_packets_}};
}

bool QtmClientSource::connectNow(std::string* why) {
  addrinfo hints{}, *res = nullptr;
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  if (const int rc = getaddrinfo(host_.c_str(), std::to_string(port_).c_str(), &hints, &res); rc != 0 || !res) {
    *why = describe() + ": " + (rc != 0 ? gai_strerror(rc) : "no address");
    return false;
  }
  int fd = socket(res->ai_family, res->ai_socktype | SOCK_CLOEXEC, res->ai_protocol);
  bool ok = fd >= 0 && ::connect(fd, res->ai_addr, res->ai_addrlen) == 0;
  const int err = errno;
  freeaddrinfo(res);
  if (!ok) {
    if (fd >= 0) ::close(fd);
    *why = describe() + ": " + std::strerror(err);
    return false;
  }
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  fd_ = fd;
  reader_.reset();
  return true;
}

void QtmClientSource::disconnect(const std::string& why) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  link_.lost(why);
  spdlog::warn("QTM {}: {}", describe(), why);
}

void QtmClientSource::send(const std::string& cmd) {
  const auto b = encodeQtmString(QtmPacketType::kCommand, cmd);
  if (fd_ >= 0 && ::send(fd_, b.data(), b.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(b.size())) {
    spdlog::warn("QTM: could not send '{}'", cmd);
  }
}

void QtmClientSource::onPacket(const QtmPacket& p) {
  const std::string t = p.text();
  if (p.type == static_cast<uint32_t>(QtmPacketType::kCommand)) {
    if (t == "QTM RT Interface connected") {
      send("Version 1.25");
    } else if (t.rfind("Version set", 0) == 0) {
      send("GetParameters 3D");
    }
  } else if (p.type == static_cast<uint32_t>(QtmPacketType::kXml)) {
    send("StreamFrames AllFrames " + component_);
    link_.handshakeDone();
  } else if (p.type == static_cast<uint32_t>(QtmPacketType::kError)) {
    ++error_packets_;
    spdlog::warn("QTM error: {}", t);
  }
}

long QtmClientSource::read(uint8_t* buf, size_t n, int timeout_ms, int64_t* recv) {
  // A success starts the handshake.
  if (fd_ < 0 && !connectWhenDue(
                     link_, timeout_ms, [&](std::string* why) { return connectNow(why); }, true))
    return 0;
  pollfd p{fd_, POLLIN, 0};
  if (poll(&p, 1, timeout_ms) <= 0) return 0;
  const ssize_t got = ::recv(fd_, buf, n, 0);
  *recv = nowUtime();
  if (got <= 0) {
    if (got < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
    disconnect("the server went away");
    return 0;
  }
  packets_.clear();
  reader_.feed(buf, static_cast<size_t>(got), packets_);
  for (const auto& pk : packets_) onPacket(pk);
  if (reader_.error()) {
    disconnect("bad packet size: the stream is out of step");
    return got;  // hand on what came (the decoder counts it), then start over
  }
  return got;
}

}  // namespace mocart::drivers
