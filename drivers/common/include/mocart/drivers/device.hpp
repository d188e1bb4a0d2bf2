// Device backends: a byte source (serial port, pipe, socket) feeds a protocol decoder (pure parser + conversion
// to bus messages); the device loop publishes, captures raw bytes on request and reports STATUS.
#pragma once

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/convert.hpp"
#include "mocart/drivers/source.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace lcm {
class LCM;
}

namespace mocart {
class StatusReporter;
}

namespace mocart::drivers {

using Counters = std::vector<std::pair<std::string, int64_t>>;

/// A decoded sample as its bus message (common's toLcm) on its channel (ENCODERS, GYRO), at its time_us.
Outgoing outgoing(const StampedEncoders& s);
Outgoing outgoing(const StampedGyro& s);

/// Mocap frames as their bus messages: MOCAP_LAYOUT when one is due (the first frame, new markers, a second of frame
/// time since the last), then MOCAP_POINTS (compact_markers.hpp).
class MocapOutgoing {
 public:
  void add(const StampedMocap& s, std::vector<Outgoing>& out) {
    w_.writeMocap(s, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t t) {
      out.push_back(Outgoing{t, ch, b});
    });
  }
  /// Marker positions beyond +-2,147 m (int32 micrometres), sent as not seen.
  int64_t outOfRange() const { return w_.outOfRange(); }

 private:
  compact::MarkerChannelWriter w_{channels::kMocap};
};

/// Bytes with their receive time in, bus messages out. Deterministic: the same bytes and receive times give the
/// same messages (re-parsing a raw capture reproduces the live messages exactly).
class ByteDecoder {
 public:
  virtual ~ByteDecoder() = default;
  virtual void decode(const uint8_t* data, size_t n, int64_t recv_utime, std::vector<Outgoing>& out) = 0;
  virtual Counters counters() const = 0;
  virtual int64_t errors() const = 0;   ///< bad frames (CRC, unparsable)
  virtual int64_t seqGaps() const = 0;  ///< frames the device's own sequence says are missing
  /// The byte stream started again (a new connection): drop any partial packet.
  virtual void streamRestarted() {}
};

class ByteSource {
 public:
  virtual ~ByteSource() = default;
  /// >0 bytes (recv_utime set), 0 nothing yet, -1 finished for good.
  virtual long read(uint8_t* buf, size_t n, int timeout_ms, int64_t* recv_utime) = 0;
  /// STATUS state: "opening", "handshake", "running", "reconnecting" (Reconnector::statusState: with the last error
  /// while not connected).
  virtual std::string state() const = 0;
  virtual Counters counters() const = 0;
  virtual std::string describe() const = 0;
  /// Increments with every new connection or reopening (0 for sources that cannot restart).
  virtual int64_t generation() const { return 0; }
};

/// Runs until stopped: read, decode, publish; raw_channel "" = no raw capture. A stream restart is passed to the
/// decoder and, in the raw capture, marked by an empty raw_bytes_t so that re-parsing restarts at the same place.
int runDevice(ByteSource& src, ByteDecoder& dec, lcm::LCM& bus, StatusReporter& status, const std::string& raw_channel);

}  // namespace mocart::drivers
