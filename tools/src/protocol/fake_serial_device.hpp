// The fake serial devices of mocart-fake-serial: the frames a KVH Format A gyro, a DSP-3000 or the mocart encoder
// board would write (FakeSerialDevice, deterministic for a seed), and the pseudo-terminal that carries them to a
// driver with unplugging on SIGUSR1 (runFakeSerial).
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace mocart::tools {

struct FakeSerialOptions {
  std::string protocol = "kvh_format_a";  ///< kvh_format_a | dsp3000 | mcu
  double rate = 100;                      ///< frames per second
  double yaw_rate = 0.1;                  ///< gyro: constant yaw rate, rad/s
  double speed_mps = 1.0;                 ///< encoders: cart speed (4096 counts per 0.2032 m wheel)
  int garbage_every = 0;                  ///< kvh_format_a: 1..20 random bytes after every Nth frame (0 = none)
  int bad_crc_every = 0;                  ///< kvh_format_a: every Nth frame with a wrong CRC (0 = none)
  uint64_t seed = 1;                      ///< seed of the garbage bytes
};

/// The device's output, frame by frame.
class FakeSerialDevice {
 public:
  explicit FakeSerialDevice(FakeSerialOptions o);
  /// Bytes the driver sent: DSP-3000 mode letters R, A, P and Z (zero the integrated angle).
  void command(const uint8_t* data, size_t n);
  /// The next frame (with its garbage, if any).
  std::vector<uint8_t> next();
  int64_t frames() const { return k_; }
  int64_t badCrcSent() const { return bad_sent_; }
  int64_t garbageSent() const { return garbage_sent_; }
  char mode() const { return mode_; }

 private:
  FakeSerialOptions o_;
  std::mt19937_64 rng_;
  int64_t k_ = 0, bad_sent_ = 0, garbage_sent_ = 0;
  char mode_ = 'R';
  double integrated_deg_ = 0;
};

struct FakeSerialRun {
  std::string link;         ///< path of the symlink to the pty slave (what the driver opens)
  std::string command_log;  ///< append every byte the driver sends here ("" = no)
  double replug_delay_s = 1.0;
  int64_t count = 0;  ///< stop after this many frames (0 = until stopped)
  int burst = 1;      ///< frames per write: N frames written together every N periods
};

/// mocart-fake-serial: serves the device on a pty until stopped (SIGINT/SIGTERM) or count frames; SIGUSR1 unplugs
/// it for replug_delay_s. Throws std::runtime_error if the pty cannot be made. Returns kExitOk.
int runFakeSerial(const FakeSerialOptions& o, const FakeSerialRun& r);

}  // namespace mocart::tools
