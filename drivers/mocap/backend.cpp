// The mocap driver's device backends: a QTM real-time client, or a C3D/TRC file replayed as a live stream.
#include "mocap_decoders.hpp"
#include "qtm_client.hpp"

#include "mocart/channels.hpp"
#include "mocart/drivers/backend.hpp"

namespace mocart::drivers {

Backend makeBackend(const SessionConfig& cfg, const DeviceOverrides& o) {
  MocapDeviceConfig m = cfg.drivers.mocap;
  if (o.raw) m.raw_capture = true;
  const std::string file = cfg.source_file.empty() ? "(command line)" : cfg.source_file;
  Backend b;
  if (m.source == "qtm") {
    if (!o.device.empty()) {
      const auto colon = o.device.rfind(':');
      m.host = o.device.substr(0, colon);
      if (colon != std::string::npos) m.port = std::stoi(o.device.substr(colon + 1));
    }
    b.decoder = std::make_unique<QtmDecoder>(m);
    b.source = std::make_unique<QtmClientSource>(m.host, m.port, m.component);
    if (m.raw_capture) b.raw_channel = channels::kRawMocap;
    return b;
  }
  if (!o.device.empty()) m.file = o.device;
  return makeFileBackend(m, file);
}

}  // namespace mocart::drivers
