// The QTM decoder with a frame transform picked by the first byte, on arbitrary bytes from the QTM socket: every
// MOCAP message it publishes must be a well-formed mocap_frame_t (markers within the type's limit).
#include "decoder_check.hpp"
#include "decoder_configs.hpp"

using namespace mocart;
using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  QtmDecoder dec(fuzz::mocapConfigFor(data[0]));
  fuzz::runDecoder(dec, data + 1, size - 1);
  return 0;
}
