#include "fake_serial_device.hpp"

#include "dsp3000.hpp"
#include "kvh_format_a.hpp"
#include "mcu_protocol.hpp"

#include "mocart/core/geometry.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace mocart::tools {

FakeSerialDevice::FakeSerialDevice(FakeSerialOptions o) : o_(std::move(o)), rng_(o_.seed) {}

void FakeSerialDevice::command(const uint8_t* data, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (data[i] == 'R' || data[i] == 'A' || data[i] == 'P') mode_ = static_cast<char>(data[i]);
    if (data[i] == 'Z') integrated_deg_ = 0;
  }
}

std::vector<uint8_t> FakeSerialDevice::next() {
  const int64_t k = k_++;
  std::vector<uint8_t> frame;
  if (o_.protocol == "kvh_format_a") {
    drivers::KvhAFrame f;
    f.gyro = {0.0f, 0.0f, static_cast<float>(o_.yaw_rate)};
    f.accel = {0.0f, 0.0f, 1.0f};
    f.status = 0x77;
    f.seq = static_cast<uint8_t>(k & 127);
    f.temperature_c = 30;
    auto b = drivers::encodeKvhA(f);
    if (o_.bad_crc_every > 0 && k % o_.bad_crc_every == o_.bad_crc_every - 1) {
      b[12] ^= 0x01;  // a flipped bit in the payload: the CRC no longer matches
      ++bad_sent_;
    }
    frame.assign(b.begin(), b.end());
    if (o_.garbage_every > 0 && k % o_.garbage_every == o_.garbage_every - 1) {
      const size_t n = 1 + rng_() % 20;
      for (size_t i = 0; i < n; ++i) frame.push_back(static_cast<uint8_t>(rng_()));
      ++garbage_sent_;
    }
  } else if (o_.protocol == "dsp3000") {
    const double deg_s = o_.yaw_rate * 180.0 / kPi;
    integrated_deg_ += deg_s / o_.rate;
    const double v = mode_ == 'R' ? deg_s : mode_ == 'A' ? deg_s / o_.rate : integrated_deg_;
    char line[64];
    const int n = std::snprintf(line, sizeof line, "      %.6f   1\r\n", v);
    frame.assign(line, line + n);
  } else {
    const double counts_per_m = 4096.0 / (kPi * 0.2032);
    const auto period = static_cast<uint64_t>(1e6 / o_.rate);
    drivers::McuCounts c;
    c.seq = static_cast<uint32_t>(k);
    c.device_time_us = static_cast<uint32_t>(static_cast<uint64_t>(k) * period);
    const auto counts =
        static_cast<int32_t>(std::llround(o_.speed_mps * static_cast<double>(k) / o_.rate * counts_per_m));
    c.left = counts;
    c.right = counts;
    const auto b = drivers::encodeMcuCounts(c);
    frame.assign(b.begin(), b.end());
  }
  return frame;
}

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

int runFakeSerial(const FakeSerialOptions& o, const FakeSerialRun& r) {
  std::signal(SIGUSR1, onUsr1);
  Pty pty;
  if (!pty.open(r.link)) throw std::runtime_error("cannot create a pty at " + r.link + ": " + std::strerror(errno));
  FakeSerialDevice dev(o);
  std::vector<uint8_t> pending;  // frames of the current burst
  const int64_t period = static_cast<int64_t>(1e6 / o.rate);
  int64_t next = nowUtime();
  while (!stopRequested() && (r.count == 0 || dev.frames() < r.count)) {
    if (g_unplug) {
      g_unplug = 0;
      pty.close(r.link);
      pending.clear();
      spdlog::info("unplugged for {} s", r.replug_delay_s);
      sleepUntil(nowUtime() + static_cast<int64_t>(r.replug_delay_s * 1e6));
      if (!pty.open(r.link)) throw std::runtime_error("cannot create a pty at " + r.link);
      next = nowUtime();
    }
    if (!sleepUntil(next)) break;
    next += period;
    uint8_t in[64];  // commands from the driver (DSP-3000 mode letters)
    const ssize_t got = read(pty.master, in, sizeof in);
    if (got > 0) {
      if (!r.command_log.empty()) {
        if (FILE* f = std::fopen(r.command_log.c_str(), "ab")) {
          std::fwrite(in, 1, static_cast<size_t>(got), f);
          std::fclose(f);
        }
      }
      dev.command(in, static_cast<size_t>(got));
    }
    const auto frame = dev.next();
    pending.insert(pending.end(), frame.begin(), frame.end());
    if (dev.frames() % r.burst == 0) {
      if (write(pty.master, pending.data(), pending.size()) < 0 && errno != EAGAIN) {
        spdlog::warn("write failed: {}", std::strerror(errno));
      }
      pending.clear();
    }
  }
  pty.close(r.link);
  spdlog::info("wrote {} frames ({} with a bad CRC, {} followed by garbage)", dev.frames(), dev.badCrcSent(),
               dev.garbageSent());
  return kExitOk;
}

}  // namespace mocart::tools
