// mocart-fake-serial: a fake serial device on a pseudo-terminal, writing real frames of a device protocol, for
// testing drivers without hardware. The slave side appears at --link (like a udev symlink). SIGUSR1 "unplugs" the
// device: the pty is closed, the link removed, and after --replug-delay a new pty appears at the same link.
// --burst N writes N frames at once every N periods (a USB adapter's latency timer: 16 frames per 16 ms at 1 kHz);
// --garbage-every and --bad-crc-every mix in random bytes and frames with a wrong CRC (KVH Format A).
#include "dsp3000.hpp"
#include "kvh_format_a.hpp"
#include "mcu_protocol.hpp"

#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

namespace {
volatile std::sig_atomic_t g_unplug = 0;
extern "C" void onUsr1(int) { g_unplug = 1; }

struct Pty {
  int master = -1, slave = -1;
  bool open(const std::string& link) {
    char name[256];
    if (openpty(&master, &slave, name, nullptr, nullptr) != 0) return false;
    termios t{};
    tcgetattr(slave, &t);
    cfmakeraw(&t);  // no echo of the device's own output before the driver configures the port
    tcsetattr(slave, TCSANOW, &t);
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    unlink(link.c_str());
    if (symlink(name, link.c_str()) != 0) return false;
    spdlog::info("device at {} -> {}", link, name);
    return true;
  }
  void close(const std::string& link) {
    unlink(link.c_str());
    if (slave >= 0) ::close(slave);
    if (master >= 0) ::close(master);
    master = slave = -1;
  }
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocart-fake-serial: a fake device on a pseudo-terminal"};
  std::string protocol = "kvh_format_a", link, command_log;
  double rate = 100, yaw_rate = 0.1, speed_mps = 1.0, replug_delay = 1.0;
  int64_t count = 0;
  int burst = 1, garbage_every = 0, bad_crc_every = 0;
  uint64_t seed = 1;
  app.add_option("--protocol", protocol, "kvh_format_a | dsp3000 | mcu")
      ->check(CLI::IsMember({"kvh_format_a", "dsp3000", "mcu"}));
  app.add_option("--link", link, "path of the symlink to the pty slave (what the driver opens)")->required();
  app.add_option("--rate", rate, "frames per second")->check(CLI::PositiveNumber);
  app.add_option("--count", count, "stop after this many frames (0 = until stopped)");
  app.add_option("--yaw-rate", yaw_rate, "gyro: constant yaw rate, rad/s");
  app.add_option("--speed", speed_mps, "encoders: cart speed, m/s (both wheels, 4096 counts per 0.2032 m wheel)");
  app.add_option("--replug-delay", replug_delay, "seconds unplugged after SIGUSR1");
  app.add_option("--command-log", command_log, "append every byte the driver sends to this file");
  app.add_option("--burst", burst, "frames per write: N frames written together every N periods (default 1)")
      ->check(CLI::Range(1, 1000));
  app.add_option("--garbage-every", garbage_every, "kvh_format_a: 1..20 random bytes after every Nth frame (0 = none)");
  app.add_option("--bad-crc-every", bad_crc_every,
                 "kvh_format_a: every Nth frame is sent with a wrong CRC (its sequence number is lost; 0 = none)");
  app.add_option("--seed", seed, "seed of the garbage bytes");
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-fake-serial");
  mocart::installStopHandler();
  std::signal(SIGUSR1, onUsr1);
  Pty pty;
  if (!pty.open(link)) {
    spdlog::error("cannot create a pty at {}", link);
    return 1;
  }
  std::mt19937_64 rng(seed);
  std::vector<uint8_t> pending;  // frames of the current burst
  int64_t bad_sent = 0, garbage_sent = 0;
  char mode = 'R';
  double integrated_deg = 0;
  const int64_t period = static_cast<int64_t>(1e6 / rate);
  int64_t next = mocart::nowUtime(), k = 0;
  const double counts_per_m = 4096.0 / (3.14159265358979 * 0.2032);
  while (!mocart::stopRequested() && (count == 0 || k < count)) {
    if (g_unplug) {
      g_unplug = 0;
      pty.close(link);
      pending.clear();
      spdlog::info("unplugged for {} s", replug_delay);
      mocart::sleepUntil(mocart::nowUtime() + static_cast<int64_t>(replug_delay * 1e6));
      if (!pty.open(link)) return 1;
      next = mocart::nowUtime();
    }
    if (!mocart::sleepUntil(next)) break;
    next += period;
    // Commands from the driver (DSP-3000 mode letters).
    uint8_t in[64];
    const ssize_t got = read(pty.master, in, sizeof in);
    if (got > 0) {
      if (!command_log.empty()) {
        if (FILE* f = std::fopen(command_log.c_str(), "ab")) {
          std::fwrite(in, 1, static_cast<size_t>(got), f);
          std::fclose(f);
        }
      }
      for (ssize_t i = 0; i < got; ++i) {
        if (in[i] == 'R' || in[i] == 'A' || in[i] == 'P') mode = static_cast<char>(in[i]);
        if (in[i] == 'Z') integrated_deg = 0;
      }
    }
    std::vector<uint8_t> frame;
    if (protocol == "kvh_format_a") {
      mocart::drivers::KvhAFrame f;
      f.gyro = {0.0f, 0.0f, static_cast<float>(yaw_rate)};
      f.accel = {0.0f, 0.0f, 1.0f};
      f.status = 0x77;
      f.seq = static_cast<uint8_t>(k & 127);
      f.temperature_c = 30;
      auto b = mocart::drivers::encodeKvhA(f);
      if (bad_crc_every > 0 && k % bad_crc_every == bad_crc_every - 1) {
        b[12] ^= 0x01;  // a flipped bit in the payload: the CRC no longer matches
        ++bad_sent;
      }
      frame.assign(b.begin(), b.end());
      if (garbage_every > 0 && k % garbage_every == garbage_every - 1) {
        const size_t n = 1 + rng() % 20;
        for (size_t i = 0; i < n; ++i) frame.push_back(static_cast<uint8_t>(rng()));
        ++garbage_sent;
      }
    } else if (protocol == "dsp3000") {
      const double deg_s = yaw_rate * 180.0 / 3.14159265358979;
      integrated_deg += deg_s / rate;
      const double v = mode == 'R' ? deg_s : mode == 'A' ? deg_s / rate : integrated_deg;
      char line[64];
      const int n = std::snprintf(line, sizeof line, "      %.6f   1\r\n", v);
      frame.assign(line, line + n);
    } else {
      mocart::drivers::McuCounts c;
      c.seq = static_cast<uint32_t>(k);
      c.device_time_us = static_cast<uint32_t>(static_cast<uint64_t>(k) * static_cast<uint64_t>(period));
      const auto counts = static_cast<int32_t>(std::llround(speed_mps * static_cast<double>(k) / rate * counts_per_m));
      c.left = counts;
      c.right = counts;
      const auto b = mocart::drivers::encodeMcuCounts(c);
      frame.assign(b.begin(), b.end());
    }
    pending.insert(pending.end(), frame.begin(), frame.end());
    ++k;
    if (k % burst == 0) {
      if (write(pty.master, pending.data(), pending.size()) < 0 && errno != EAGAIN) {
        spdlog::warn("write failed: {}", std::strerror(errno));
      }
      pending.clear();
    }
  }
  pty.close(link);
  spdlog::info("wrote {} frames ({} with a bad CRC, {} followed by garbage)", k, bad_sent, garbage_sent);
  return 0;
}
