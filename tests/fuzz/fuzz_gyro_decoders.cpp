// The gyro decoders (KVH Format A, DSP-3000) with a configuration picked by the first byte, on arbitrary device
// bytes: every GYRO message they publish must be a well-formed gyro_t.
#include "decoder_check.hpp"
#include "gyro_decoders.hpp"

using namespace mocart;
using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t c = data[0];
  GyroDeviceConfig cfg;
  cfg.protocol = (c & 1) ? "dsp3000" : "kvh_format_a";
  cfg.axis = (c >> 1) % 3 == 0 ? "x" : (c >> 1) % 3 == 1 ? "y" : "z";
  cfg.sign = (c & 8) ? -1 : 1;
  cfg.units = (c & 16) ? "deg" : "rad";
  cfg.output = (c & 32) ? "delta_angle" : "rate";
  cfg.dsp3000_mode = (c >> 6) == 0 ? "rate" : (c >> 6) == 1 ? "incremental" : "integrated";
  cfg.rate_hz = (c & 4) ? 0 : 100000;  // the default, and the largest the config accepts
  cfg.baud = (c & 2) ? 0 : 1;          // the default, and the smallest
  auto dec = makeGyroDecoder(cfg);
  fuzz::runDecoder(*dec, data + 1, size - 1);
  return 0;
}
