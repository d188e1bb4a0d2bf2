// mocart-reparse: re-parses raw captures (RAW_GYRO, RAW_ENCODERS, RAW_MOCAP) in a log with the drivers' decoders, as
// configured, and writes the sensor messages they give. With the configuration of the live run, the result is
// identical to the live messages (tests/integration/gyro_pty.sh checks this).
#include "encoder_decoders.hpp"
#include "gyro_decoders.hpp"
#include "mocap_decoders.hpp"

#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <mocart/raw_bytes_t.hpp>

#include <memory>

int main(int argc, char** argv) {
  CLI::App app{"mocart-reparse: sensor messages from the raw captures in a log"};
  std::string in, out, config_path;
  app.add_option("input", in, "log with RAW_* channels")->required()->check(CLI::ExistingFile);
  app.add_option("-o,--out", out, "output log (the re-parsed sensor messages)")->required();
  app.add_option("--config", config_path, "session config of the capture (drivers.* sections)")
      ->check(CLI::ExistingFile);
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-reparse");
  return mocart::guardedMain([&] {
    const auto cfg = mocart::loadSessionConfig(config_path);
    std::unique_ptr<mocart::drivers::ByteDecoder> gyro = mocart::drivers::makeGyroDecoder(cfg.drivers.gyro);
    std::unique_ptr<mocart::drivers::ByteDecoder> enc;
    const auto& e = cfg.drivers.encoders;
    if (e.source == "serial")
      enc = std::make_unique<mocart::drivers::McuDecoder>(e);
    else if (!e.chardev.empty())
      enc = std::make_unique<mocart::drivers::CounterEventDecoder>(e);
    else
      enc = std::make_unique<mocart::drivers::SysfsDecoder>(e);
    auto mocap = std::make_unique<mocart::drivers::QtmDecoder>(cfg.drivers.mocap);
    mocart::LogReader r(in);
    mocart::LogWriter w(out);
    mocart::LogEvent ev;
    std::vector<mocart::drivers::Outgoing> msgs;
    int64_t raws = 0, written = 0, bad = 0;
    while (r.next(ev)) {
      mocart::drivers::ByteDecoder* d = ev.channel == mocart::channels::kRawGyro       ? gyro.get()
                                        : ev.channel == mocart::channels::kRawEncoders ? enc.get()
                                        : ev.channel == mocart::channels::kRawMocap
                                            ? static_cast<mocart::drivers::ByteDecoder*>(mocap.get())
                                            : nullptr;
      if (!d) continue;
      auto raw = mocart::decode<mocart::raw_bytes_t>(ev.data.data(), ev.data.size());
      if (!raw) {
        ++bad;
        continue;
      }
      ++raws;
      msgs.clear();
      if (raw->num_bytes == 0) {
        d->streamRestarted();  // the driver's connection started again here
        continue;
      }
      d->decode(raw->data.data(), raw->data.size(), raw->utime, msgs);
      for (const auto& m : msgs) w.write(ev.timestamp_us, m.channel, m.bytes), ++written;
    }
    spdlog::info("{} raw captures -> {} sensor messages{}", raws, written,
                 bad ? ", " + std::to_string(bad) + " undecodable raw messages skipped" : std::string());
    if (!r.damageReport().empty()) spdlog::warn("input damaged: {}", r.damageReport());
    return 0;
  });
}
