// Shared by the decoder targets: feed a ByteDecoder the fuzz bytes in chunks with increasing receive times, and
// require that every message it produces is a well-formed message of its channel's type (wire::check).
#pragma once

#include "fuzz_input.hpp"
#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/convert.hpp"
#include "mocart/drivers/device.hpp"

namespace mocart::fuzz {

inline void requireValidMessage(const drivers::Outgoing& o) {
  std::string why;
  bool ok = false;
  if (o.channel == channels::kGyro)
    ok = decode<gyro_t>(o.bytes.data(), o.bytes.size(), &why).has_value();
  else if (o.channel == channels::kEncoders)
    ok = decode<encoders_t>(o.bytes.data(), o.bytes.size(), &why).has_value();
  else if (o.channel == channels::kMocapPoints)
    ok = decode<mocap_points_t>(o.bytes.data(), o.bytes.size(), &why).has_value();
  else if (o.channel == channels::kMocapLayout)
    ok = compact::soundLayout(o.bytes.data(), o.bytes.size()) || (why = "not a sound layout", false);
  else
    why = "unexpected channel " + o.channel;
  if (!ok) std::fprintf(stderr, "decoder produced a bad message on %s: %s\n", o.channel.c_str(), why.c_str());
  FUZZ_CHECK(ok);
}

/// data: byte 0 picks the chunk size (0 = whole), byte 1 the receive-time step; the rest is the device's bytes.
/// Every message goes to sink (after the check). The same schedule drives the driver golden (driver_golden.cpp).
template <class Sink>
void runDecoder(drivers::ByteDecoder& dec, const uint8_t* data, size_t size, Sink&& sink) {
  if (size < 2) return;
  const size_t chunk = data[0] % 64;
  const int64_t step_us = 1 + data[1] * 97;
  int64_t recv = 1700000000000000;
  std::vector<drivers::Outgoing> out;
  chunked(data + 2, size - 2, chunk, [&](const uint8_t* b, size_t n) {
    recv += step_us;
    out.clear();
    dec.decode(b, n, recv, out);
    for (const auto& o : out) {
      requireValidMessage(o);
      sink(o);
    }
    if (chunk && (recv / step_us) % 7 == 0) dec.streamRestarted();
  });
  FUZZ_CHECK(dec.errors() >= 0 && dec.seqGaps() >= 0);
  for (const auto& [name, v] : dec.counters()) FUZZ_CHECK(v >= 0);
}
inline void runDecoder(drivers::ByteDecoder& dec, const uint8_t* data, size_t size) {
  runDecoder(dec, data, size, [](const drivers::Outgoing&) {});
}

}  // namespace mocart::fuzz
