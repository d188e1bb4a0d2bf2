// The gyro decoders (KVH Format A, DSP-3000) with a configuration picked by the first byte, on arbitrary device
// bytes: every GYRO message they publish must be a well-formed gyro_t.
#include "decoder_check.hpp"
#include "decoder_configs.hpp"

using namespace mocart;
using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  auto dec = makeGyroDecoder(fuzz::gyroConfigFor(data[0]));
  fuzz::runDecoder(*dec, data + 1, size - 1);
  return 0;
}
