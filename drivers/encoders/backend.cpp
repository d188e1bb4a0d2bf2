// Device backend of the encoders driver (placeholder until its protocols land).
#include "mocart/drivers/backend.hpp"

namespace mocart::drivers {

Backend makeBackend(const SessionConfig& cfg, const DeviceOverrides&) {
  throw ConfigError(cfg.source_file.empty() ? "(command line)" : cfg.source_file, "drivers.encoders.source",
                    "no device backend for this sensor yet: use --sim");
}

}  // namespace mocart::drivers
