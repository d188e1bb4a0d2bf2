// The TRC marker-file reader (mocart-mocap --source trc) on an arbitrary file: it reads, or throws MarkerFileError.
#include "fuzz_input.hpp"
#include "mocart/io/marker_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const char* units = data[0] % 3 == 0 ? "auto" : data[0] % 3 == 1 ? "mm" : "m";
  const std::string path = mocart::fuzz::writeTemp(data + 1, size - 1, ".trc");
  try {
    const auto f = mocart::drivers::readTrc(path, units);
    FUZZ_CHECK(f.frames_m.size() == f.times_s.size() && f.residuals_m.size() == f.times_s.size());
    for (const auto& fr : f.frames_m) FUZZ_CHECK(fr.size() == f.labels.size());
    FUZZ_CHECK(f.rate_hz > 0);
  } catch (const mocart::drivers::MarkerFileError&) {}
  return 0;
}
