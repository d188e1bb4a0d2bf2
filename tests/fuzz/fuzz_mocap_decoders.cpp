// The QTM decoder with a frame transform picked by the first byte, on arbitrary bytes from the QTM socket: every
// MOCAP message it publishes must be a well-formed mocap_frame_t (markers within the type's limit).
#include "decoder_check.hpp"
#include "mocap_decoders.hpp"

using namespace mocart;
using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t c = data[0];
  MocapDeviceConfig cfg;
  cfg.rotation_rpy_deg = {(c & 1) ? 90.0 : 0.0, (c & 2) ? -360.0 : 0.0, (c & 4) ? 45.0 : 0.0};
  cfg.translation_m = {(c & 8) ? 1000.0 : 0.0, (c & 16) ? -1000.0 : 0.0, 0.5};
  cfg.max_clock_drift = (c & 32) ? 0.0 : 0.01;
  QtmDecoder dec(cfg);
  fuzz::runDecoder(dec, data + 1, size - 1);
  return 0;
}
