// The encoder decoders (mocart board, Linux counter events, sysfs lines) with a configuration picked by the first
// byte, on arbitrary device bytes: every ENCODERS message they publish must be a well-formed encoders_t.
#include "decoder_check.hpp"
#include "decoder_configs.hpp"

using namespace mocart;
using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  auto dec = fuzz::encoderDecoderFor(data[0]);
  fuzz::runDecoder(*dec, data + 1, size - 1);
  return 0;
}
