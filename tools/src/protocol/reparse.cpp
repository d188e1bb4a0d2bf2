#include "reparse.hpp"

#include "encoder_decoders.hpp"
#include "gyro_decoders.hpp"
#include "mocap_decoders.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"

#include <mocart/raw_bytes_t.hpp>

#include <memory>

namespace mocart::tools {

ReparseCounts reparse(const SessionConfig& cfg, LogReader& r, LogWriter& w) {
  const std::unique_ptr<drivers::ByteDecoder> gyro = drivers::makeGyroDecoder(cfg.drivers.gyro);
  const std::unique_ptr<drivers::ByteDecoder> enc = drivers::makeEncoderDecoder(cfg.drivers.encoders);
  drivers::QtmDecoder mocap(cfg.drivers.mocap);
  ReparseCounts n;
  LogEvent ev;
  std::vector<drivers::Outgoing> msgs;
  while (r.next(ev)) {
    drivers::ByteDecoder* d = ev.channel == channels::kRawGyro       ? gyro.get()
                              : ev.channel == channels::kRawEncoders ? enc.get()
                              : ev.channel == channels::kRawMocap    ? static_cast<drivers::ByteDecoder*>(&mocap)
                                                                     : nullptr;
    if (!d) continue;
    auto raw = decode<raw_bytes_t>(ev.data.data(), ev.data.size());
    if (!raw) {
      ++n.bad;
      continue;
    }
    ++n.raws;
    if (raw->num_bytes == 0) {
      d->streamRestarted();  // the driver's connection started again here
      continue;
    }
    msgs.clear();
    d->decode(raw->data.data(), raw->data.size(), raw->utime, msgs);
    for (const auto& m : msgs) w.write(ev.timestamp_us, m.channel, m.bytes), ++n.written;
  }
  return n;
}

}  // namespace mocart::tools
