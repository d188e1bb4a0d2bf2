// The encoder decoders (mocart board, Linux counter events, sysfs lines) with a configuration picked by the first
// byte, on arbitrary device bytes: every ENCODERS message they publish must be a well-formed encoders_t.
#include "decoder_check.hpp"
#include "encoder_decoders.hpp"

using namespace mocart;
using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t c = data[0];
  EncoderDeviceConfig cfg;
  cfg.left_sign = (c & 4) ? -1 : 1;
  cfg.right_sign = (c & 8) ? -1 : 1;
  cfg.baud = (c & 16) ? 1 : 115200;
  cfg.max_clock_drift = (c & 32) ? 0.0 : 0.01;
  cfg.left_count = (c & 64) ? "count0" : "count7";
  cfg.right_count = (c & 128) ? "count1" : "countx";
  std::unique_ptr<ByteDecoder> dec;
  switch (c % 3) {
    case 0: dec = std::make_unique<McuDecoder>(cfg); break;
    case 1: dec = std::make_unique<CounterEventDecoder>(cfg); break;
    default: dec = std::make_unique<SysfsDecoder>(cfg); break;
  }
  fuzz::runDecoder(*dec, data + 1, size - 1);
  return 0;
}
