// mocart-fake-qtm: a fake Qualisys QTM real-time server (little-endian protocol) on a local TCP port. It answers
// the handshake (greeting, Version, GetParameters 3D) and streams a simulated scenario or a recorded C3D/TRC file
// as 3D, 3DRes or 3DNoLabels frames. For tests and for trying the mocap driver without a QTM computer.
#include "marker_files.hpp"
#include "qtm_protocol.hpp"

#include "mocart/config.hpp"
#include "mocart/core/sim/scenario.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <algorithm>
#include <cctype>
#include <cmath>

using namespace mocart::drivers;

namespace {

struct Source {
  std::vector<std::string> labels;
  std::vector<std::vector<QtmMarker>> frames;  // mm
  double rate_hz = 100;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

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
bool serve(int fd, const Source& src, bool extra, int64_t max_frames, double speed) {
  sendAll(fd, encodeQtmString(QtmPacketType::kCommand, "QTM RT Interface connected"));
  QtmPacketReader reader;
  std::vector<QtmPacket> packets;
  bool streaming = false;
  QtmComponent comp = QtmComponent::k3d;
  size_t k = 0;
  int64_t sent = 0, next_us = 0;
  const int64_t period_us = static_cast<int64_t>(1e6 / (src.rate_hz * speed));
  while (!mocart::stopRequested()) {
    const int64_t now = mocart::nowUtime();
    int timeout = 100;
    if (streaming) timeout = static_cast<int>(std::clamp<int64_t>((next_us - now) / 1000, 0, 100));
    pollfd p{fd, POLLIN, 0};
    const int r = poll(&p, 1, timeout);
    if (r > 0) {
      uint8_t buf[4096];
      const ssize_t got = ::recv(fd, buf, sizeof buf, 0);
      if (got <= 0) return true;  // client gone
      packets.clear();
      reader.feed(buf, static_cast<size_t>(got), packets);
      for (const auto& pk : packets) {
        const std::string cmd = lower(pk.text());
        spdlog::info("command: {}", pk.text());
        if (cmd.rfind("version ", 0) == 0) {
          sendAll(fd, encodeQtmString(QtmPacketType::kCommand, "Version set to " + pk.text().substr(8)));
        } else if (cmd.rfind("getparameters", 0) == 0) {
          sendAll(fd, encodeQtmString(QtmPacketType::kXml, qtm3dParametersXml(src.labels, src.rate_hz)));
        } else if (cmd == "streamframes stop") {
          streaming = false;
        } else if (cmd.rfind("streamframes ", 0) == 0) {
          comp = cmd.find("3dnolabels") != std::string::npos ? QtmComponent::k3dNoLabels
                 : cmd.find("3dres") != std::string::npos    ? QtmComponent::k3dRes
                                                             : QtmComponent::k3d;
          streaming = true;
          k = 0;
          next_us = mocart::nowUtime();
        } else {
          sendAll(fd, encodeQtmString(QtmPacketType::kError, "Parse error"));
        }
      }
    }
    if (reader.error()) return true;
    if (streaming && mocart::nowUtime() >= next_us) {
      if (k >= src.frames.size() || (max_frames > 0 && sent >= max_frames)) {
        sendAll(fd, encodeQtmPacket(QtmPacketType::kNoMoreData, {}));
        streaming = false;
        continue;
      }
      QtmFrame f;
      f.frame_number = static_cast<uint32_t>(k + 1);
      f.timestamp_us = static_cast<uint64_t>(std::llround(static_cast<double>(k) * 1e6 / src.rate_hz));
      f.component = comp;
      f.markers = src.frames[k];
      if (!sendAll(fd, encodeQtmData(f, extra))) return true;
      ++k;
      ++sent;
      next_us += period_us;
    }
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocart-fake-qtm: a fake QTM real-time server on a local TCP port"};
  int port = 22223;
  std::string bind_addr = "127.0.0.1", scenario, c3d, trc;
  uint64_t seed = 1;
  int64_t max_frames = 0;
  double speed = 1.0;
  bool extra = false, once = false;
  app.add_option("--port", port, "TCP port (0 = any free port, printed)");
  app.add_option("--bind", bind_addr, "address to listen on (only local addresses: it is a test server)");
  app.add_option("--sim", scenario, "stream a simulated scenario's markers (cart frame)");
  app.add_option("--seed", seed, "simulation seed");
  app.add_option("--c3d", c3d, "stream a C3D file")->check(CLI::ExistingFile);
  app.add_option("--trc", trc, "stream a TRC file")->check(CLI::ExistingFile);
  app.add_option("--frames", max_frames, "stream at most this many frames per session (0 = all)");
  app.add_option("--speed", speed, "stream at this multiple of the frame rate")->check(CLI::PositiveNumber);
  app.add_flag("--extra-component", extra, "add an unknown component to every frame (clients must skip it)");
  app.add_flag("--once", once, "exit after the first client disconnects");
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-fake-qtm");
  mocart::installStopHandler();
  Source src;
  try {
    if (!c3d.empty() || !trc.empty()) {
      const MarkerFile f = c3d.empty() ? readTrc(trc) : readC3d(c3d);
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
    } else {
      const auto cfg = mocart::scenarioFor(scenario.empty() ? "straight_20m" : scenario, mocart::loadSessionConfig(""));
      mocart::sim::Scenario sc(cfg, seed, 0);
      src.labels = mocart::sim::Scenario::markerLabels();
      src.rate_hz = cfg.mocap.rate_hz;
      for (const auto& fr : sc.mocap()) {
        std::vector<QtmMarker> ms;
        for (const auto& m : fr.markers) {
          QtmMarker q;
          const float nan = std::nanf("");
          q.x_mm = m.visible ? static_cast<float>(m.p_m.x() * 1e3) : nan;
          q.y_mm = m.visible ? static_cast<float>(m.p_m.y() * 1e3) : nan;
          q.z_mm = m.visible ? static_cast<float>(m.p_m.z() * 1e3) : nan;
          q.residual_mm = m.visible ? static_cast<float>(m.residual_m * 1e3) : -1.0f;
          q.id = static_cast<uint32_t>(m.id + 1);
          ms.push_back(q);
        }
        src.frames.push_back(std::move(ms));
      }
    }
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  const int ls = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int one = 1;
  setsockopt(ls, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  if (inet_pton(AF_INET, bind_addr.c_str(), &a.sin_addr) != 1 ||
      bind(ls, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || listen(ls, 4) != 0) {
    spdlog::error("cannot listen on {}:{}: {}", bind_addr, port, std::strerror(errno));
    return 1;
  }
  socklen_t len = sizeof a;
  getsockname(ls, reinterpret_cast<sockaddr*>(&a), &len);
  std::printf("listening %d\n", ntohs(a.sin_port));
  std::fflush(stdout);
  spdlog::info("{} frames of {} markers at {} Hz on {}:{}", src.frames.size(), src.labels.size(), src.rate_hz,
               bind_addr, ntohs(a.sin_port));
  while (!mocart::stopRequested()) {
    pollfd p{ls, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const int fd = accept4(ls, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    spdlog::info("client connected");
    const bool go_on = serve(fd, src, extra, max_frames, speed);
    ::close(fd);
    spdlog::info("client disconnected");
    if (!go_on || once) break;
  }
  ::close(ls);
  return 0;
}
