// The gyro driver's device backend: KVH Format A or DSP-3000 over a serial port.
#include "gyro_decoders.hpp"

#include "mocart/channels.hpp"
#include "mocart/drivers/backend.hpp"
#include "mocart/drivers/serial_port.hpp"

#include <spdlog/spdlog.h>

namespace mocart::drivers {

Backend makeBackend(const SessionConfig& cfg, const DeviceOverrides& o) {
  GyroDeviceConfig g = cfg.drivers.gyro;
  if (!o.device.empty()) g.device = o.device;
  if (o.baud) g.baud = o.baud;
  if (o.raw) g.raw_capture = true;
  const std::string file = cfg.source_file.empty() ? "(command line)" : cfg.source_file;
  const int baud = defaultGyroBaud(g);
  if (!isSupportedBaud(baud)) {
    throw ConfigError(
        file, "drivers.gyro.baud",
        "unsupported baud " + std::to_string(baud) + " (expected a standard rate such as 38400, 115200, 921600)");
  }
  Backend b;
  b.decoder = makeGyroDecoder(g);
  std::function<void(SerialPort&)> on_open;
  if (g.protocol == "dsp3000") {
    const std::string cmd = dsp3000Command(static_cast<Dsp3000Decoder*>(b.decoder.get())->mode());
    const bool zero = g.zero_on_start;
    on_open = [cmd, zero](SerialPort& p) {
      // Select the output mode (and zero the integrated angle) every time the device is (re)opened.
      p.writeAll(cmd.data(), cmd.size());
      if (zero) p.writeAll(kDsp3000Zero, 1);
      spdlog::info("DSP-3000: sent mode command '{}'{}", cmd, zero ? " and zero" : "");
    };
  }
  b.source = makeSerialSource(g.device, baud, g.protocol, on_open);
  if (g.raw_capture) b.raw_channel = channels::kRawGyro;
  return b;
}

}  // namespace mocart::drivers
