#include "fake_qtm_server.hpp"

#include "mocart/config.hpp"
#include "mocart/process.hpp"
#include "mocart/sim/scenario.hpp"

#include <spdlog/spdlog.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace mocart::tools {

using drivers::QtmComponent;
using drivers::QtmMarker;
using drivers::QtmPacketType;

QtmStream qtmStreamFromFile(const drivers::MarkerFile& f) {
  QtmStream src;
  src.labels = f.labels;
  src.rate_hz = f.rate_hz;
  for (size_t j = 0; j < f.frames_m.size(); ++j) {
    const auto& fr = f.frames_m[j];
    std::vector<QtmMarker> ms;
    for (size_t i = 0; i < fr.size(); ++i) {
      QtmMarker q;
      const Eigen::Vector3d mm = fr[i] * 1e3;  // NaN stays NaN: not seen
      q.x_mm = static_cast<float>(mm.x()), q.y_mm = static_cast<float>(mm.y()), q.z_mm = static_cast<float>(mm.z());
      const double res = f.residuals_m[j][i];
      q.residual_mm = std::isfinite(res) ? static_cast<float>(res * 1e3) : -1.0f;
      q.id = static_cast<uint32_t>(i + 1);
      ms.push_back(q);
    }
    src.frames.push_back(std::move(ms));
  }
  return src;
}

QtmStream qtmStreamFromScenario(const std::string& scenario, uint64_t seed, const std::string& config) {
  const auto cfg = scenarioFor(scenario, loadSessionConfig(config));
  sim::Scenario sc(cfg, seed, 0);
  QtmStream src;
  src.labels = sim::Scenario::markerLabels();
  src.rate_hz = cfg.mocap.rate_hz;
  const float nan = std::nanf("");
  sim::Scenario::MocapStream frames(sc);
  MocapFrame fr;
  while (frames.next(fr)) {
    if (src.frames.empty()) {  // every frame has the same markers: the subject's, the scene's, the extra ones
      src.labels.clear();
      for (const auto& m : fr.markers) src.labels.push_back(m.label);
    }
    std::vector<QtmMarker> ms;
    for (const auto& m : fr.markers) {
      QtmMarker q;
      q.x_mm = m.visible ? static_cast<float>(m.p_m.x() * 1e3) : nan;
      q.y_mm = m.visible ? static_cast<float>(m.p_m.y() * 1e3) : nan;
      q.z_mm = m.visible ? static_cast<float>(m.p_m.z() * 1e3) : nan;
      q.residual_mm = m.visible ? static_cast<float>(m.residual_m * 1e3) : -1.0f;
      q.id = static_cast<uint32_t>(m.id + 1);
      ms.push_back(q);
    }
    src.frames.push_back(std::move(ms));
  }
  return src;
}

std::vector<uint8_t> FakeQtmSession::greeting() {
  return drivers::encodeQtmString(QtmPacketType::kCommand, "QTM RT Interface connected");
}

bool FakeQtmSession::onBytes(const uint8_t* data, size_t n, std::vector<uint8_t>& reply) {
  auto add = [&](const std::vector<uint8_t>& b) { reply.insert(reply.end(), b.begin(), b.end()); };
  packets_.clear();
  reader_.feed(data, n, packets_);
  for (const auto& pk : packets_) {
    std::string cmd = pk.text();
    std::transform(cmd.begin(), cmd.end(), cmd.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    spdlog::info("command: {}", pk.text());
    if (cmd.rfind("version ", 0) == 0) {
      add(drivers::encodeQtmString(QtmPacketType::kCommand, "Version set to " + pk.text().substr(8)));
    } else if (cmd.rfind("getparameters", 0) == 0) {
      add(drivers::encodeQtmString(QtmPacketType::kXml, drivers::qtm3dParametersXml(src_.labels, src_.rate_hz)));
    } else if (cmd == "streamframes stop") {
      streaming_ = false;
    } else if (cmd.rfind("streamframes ", 0) == 0) {
      comp_ = cmd.find("3dnolabels") != std::string::npos ? QtmComponent::k3dNoLabels
              : cmd.find("3dres") != std::string::npos    ? QtmComponent::k3dRes
                                                          : QtmComponent::k3d;
      streaming_ = true;
      k_ = 0;
    } else {
      add(drivers::encodeQtmString(QtmPacketType::kError, "Parse error"));
    }
  }
  return !reader_.error();
}

std::vector<uint8_t> FakeQtmSession::nextFrame() {
  if (k_ >= src_.frames.size() || (max_ > 0 && sent_ >= max_)) {
    streaming_ = false;
    return drivers::encodeQtmPacket(QtmPacketType::kNoMoreData, {});
  }
  drivers::QtmFrame f;
  f.frame_number = static_cast<uint32_t>(k_ + 1);
  f.timestamp_us = static_cast<uint64_t>(std::llround(static_cast<double>(k_) * 1e6 / src_.rate_hz));
  f.component = comp_;
  f.markers = src_.frames[k_];
  ++k_;
  ++sent_;
  return drivers::encodeQtmData(f, extra_);
}

namespace {

bool sendAll(int fd, const std::vector<uint8_t>& b) {
  size_t off = 0;
  while (off < b.size()) {
    const ssize_t w = ::send(fd, b.data() + off, b.size() - off, MSG_NOSIGNAL);
    if (w <= 0) return false;
    off += static_cast<size_t>(w);
  }
  return true;
}

// Serves one client until it disconnects. Returns false if the server should stop.
bool serve(int fd, const QtmStream& src, const FakeQtmOptions& o) {
  FakeQtmSession session(src, o.extra_component, o.max_frames);
  sendAll(fd, FakeQtmSession::greeting());
  int64_t next_us = 0;
  const int64_t period_us = static_cast<int64_t>(1e6 / (src.rate_hz * o.speed));
  std::vector<uint8_t> reply;
  while (!stopRequested()) {
    const int64_t now = nowUtime();
    int timeout = 100;
    if (session.streaming()) timeout = static_cast<int>(std::clamp<int64_t>((next_us - now) / 1000, 0, 100));
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, timeout) > 0) {
      uint8_t buf[4096];
      const ssize_t got = ::recv(fd, buf, sizeof buf, 0);
      if (got <= 0) return true;  // client gone
      const bool was_streaming = session.streaming();
      reply.clear();
      const bool ok = session.onBytes(buf, static_cast<size_t>(got), reply);
      sendAll(fd, reply);
      if (!ok) return true;
      if (session.streaming() && !was_streaming) next_us = nowUtime();
    }
    if (session.streaming() && nowUtime() >= next_us) {
      if (!sendAll(fd, session.nextFrame())) return true;
      next_us += period_us;
    }
  }
  return false;
}

}  // namespace

int runFakeQtm(const QtmStream& src, const FakeQtmOptions& o) {
  const int ls = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int one = 1;
  setsockopt(ls, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(o.port));
  if (inet_pton(AF_INET, o.bind.c_str(), &a.sin_addr) != 1 ||
      bind(ls, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || listen(ls, 4) != 0) {
    throw std::runtime_error("cannot listen on " + o.bind + ":" + std::to_string(o.port) + ": " + std::strerror(errno));
  }
  socklen_t len = sizeof a;
  getsockname(ls, reinterpret_cast<sockaddr*>(&a), &len);
  std::printf("listening %d\n", ntohs(a.sin_port));
  std::fflush(stdout);
  spdlog::info("{} frames of {} markers at {} Hz on {}:{}", src.frames.size(), src.labels.size(), src.rate_hz, o.bind,
               ntohs(a.sin_port));
  while (!stopRequested()) {
    pollfd p{ls, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const int fd = accept4(ls, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    spdlog::info("client connected");
    const bool go_on = serve(fd, src, o);
    ::close(fd);
    spdlog::info("client disconnected");
    if (!go_on || o.once) break;
  }
  ::close(ls);
  return kExitOk;
}

}  // namespace mocart::tools
