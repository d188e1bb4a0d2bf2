#include "mocart/drivers/device.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <lcm/lcm-cpp.hpp>
#include <mocart/raw_bytes_t.hpp>

#include <cstring>

namespace mocart::drivers {

Outgoing outgoing(const StampedEncoders& s) { return {s.sample.time_us, channels::kEncoders, encode(toLcm(s))}; }
Outgoing outgoing(const StampedGyro& s) { return {s.sample.time_us, channels::kGyro, encode(toLcm(s))}; }

int runDevice(ByteSource& src, ByteDecoder& dec, lcm::LCM& bus, StatusReporter& status,
              const std::string& raw_channel) {
  std::vector<uint8_t> buf(65536);
  std::vector<Outgoing> out;
  int64_t raw_seq = 0, bytes = 0, publish_failures = 0;
  std::string last_state;
  // The counts into STATUS (the decoder's and the source's named counters are strings: gathered when due, not per
  // read).
  const auto gather = [&](const std::string& state) {
    status.setState(state);
    status.set("bytes", bytes);
    for (const auto& [k, v] : dec.counters()) status.set(k, v);
    for (const auto& [k, v] : src.counters()) status.set(k, v);
    status.set("publish_failures", publish_failures);
    status.errors() = dec.errors() + publish_failures;
    status.seqGaps() = dec.seqGaps();
  };
  int64_t generation = src.generation();
  auto publishRaw = [&](int64_t utime, const uint8_t* data, long n) {
    raw_bytes_t raw;
    raw.utime = utime;
    raw.seq = raw_seq++;
    raw.source = src.describe();
    raw.num_bytes = static_cast<int32_t>(n);
    raw.data.assign(data, data + n);
    bus.publish(raw_channel, &raw);
  };
  while (!stopRequested()) {
    int64_t recv = 0;
    const long n = src.read(buf.data(), buf.size(), 100, &recv);
    if (n < 0) break;
    if (src.generation() != generation) {
      generation = src.generation();
      dec.streamRestarted();
      if (!raw_channel.empty()) publishRaw(recv, buf.data(), 0);
    }
    if (src.state() != last_state) {
      last_state = src.state();
      spdlog::info("{}: {}", src.describe(), last_state);
    }
    if (n > 0) {
      bytes += n;
      if (!raw_channel.empty()) publishRaw(recv, buf.data(), n);
      out.clear();
      dec.decode(buf.data(), static_cast<size_t>(n), recv, out);
      for (const Outgoing& o : out) {
        if (bus.publish(o.channel, o.bytes.data(), static_cast<unsigned>(o.bytes.size())) == 0)
          ++status.out();
        else
          ++publish_failures;
      }
      status.in() += static_cast<int64_t>(out.size());
    }
    // The named counters (strings built by the decoder and the source) only when STATUS is due, not per read.
    if (status.due()) {
      gather(last_state);
      status.tick();
    }
  }
  // The final counts, for the caller's last STATUS and summary.
  gather(src.state());
  return 0;
}

}  // namespace mocart::drivers
