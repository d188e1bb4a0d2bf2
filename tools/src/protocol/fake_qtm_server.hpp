// The fake Qualisys QTM real-time server of mocart-fake-qtm: what it streams (QtmStream, from a simulated scenario or
// a C3D/TRC file), the protocol of one client session (FakeQtmSession: greeting, Version, GetParameters 3D,
// StreamFrames; pure, bytes in and out) and the TCP server around it (runFakeQtm).
#pragma once

#include "mocart/io/marker_files.hpp"
#include "qtm_protocol.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace mocart::tools {

struct QtmStream {
  std::vector<std::string> labels;
  std::vector<std::vector<drivers::QtmMarker>> frames;  ///< mm; NaN = not seen
  double rate_hz = 100;
};
/// A marker file's frames (ids from 1, residual -1 where unknown).
QtmStream qtmStreamFromFile(const drivers::MarkerFile& f);
/// A simulated scenario's markers in the cart frame, with the session file's `sim` settings (its mocap rate, extra
/// body markers and scene; "" = the built-in defaults).
QtmStream qtmStreamFromScenario(const std::string& scenario, uint64_t seed, const std::string& config = "");

/// One client's session.
class FakeQtmSession {
 public:
  /// max_frames: frames per StreamFrames at most (0 = all); extra: add an unknown component to every frame.
  FakeQtmSession(const QtmStream& src, bool extra, int64_t max_frames) : src_(src), extra_(extra), max_(max_frames) {}
  /// The greeting the server sends first.
  static std::vector<uint8_t> greeting();
  /// Bytes from the client: the replies to its commands are appended to reply; a StreamFrames starts streaming from
  /// the first frame. False after a packet of impossible size (the server closes the connection).
  bool onBytes(const uint8_t* data, size_t n, std::vector<uint8_t>& reply);
  bool streaming() const { return streaming_; }
  /// While streaming: the next data packet, or at the end the "no more data" packet (and streaming stops).
  std::vector<uint8_t> nextFrame();
  int64_t sent() const { return sent_; }

 private:
  const QtmStream& src_;
  bool extra_;
  int64_t max_;
  drivers::QtmPacketReader reader_;
  std::vector<drivers::QtmPacket> packets_;
  bool streaming_ = false;
  drivers::QtmComponent comp_ = drivers::QtmComponent::k3d;
  size_t k_ = 0;
  int64_t sent_ = 0;
};

struct FakeQtmOptions {
  int port = 22223;  ///< 0 = any free port (printed on stdout: "listening <port>")
  std::string bind = "127.0.0.1";
  double speed = 1.0;  ///< multiple of the frame rate
  bool extra_component = false;
  int64_t max_frames = 0;
  bool once = false;  ///< exit after the first client disconnects
};

/// mocart-fake-qtm: serves clients one at a time until stopped. Throws std::runtime_error if it cannot listen.
int runFakeQtm(const QtmStream& src, const FakeQtmOptions& o);

}  // namespace mocart::tools
