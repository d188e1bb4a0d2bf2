// The C3D marker-file reader (mocart-mocap --source c3d, through ezc3d) on an arbitrary file: it reads, or throws
// MarkerFileError. Built only with -DMOCART_FUZZ_EZC3D=ON: ezc3d itself crashes on hostile files (SEGV in
// ezc3d::c3d::readParam, 4 GiB allocations; tests/fuzz/findings/c3d), which we cannot fix from here. Its seed is
// replayed by ctest (fuzz_replay.c3d) like every other target's.
#include "fuzz_input.hpp"
#include "mocart/io/marker_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mocart::fuzz::writeTemp(data, size, ".c3d");
  try {
    const auto f = mocart::drivers::readC3d(path, "auto");
    FUZZ_CHECK(f.frames_m.size() == f.times_s.size());
    for (const auto& fr : f.frames_m) FUZZ_CHECK(fr.size() == f.labels.size());
  } catch (const mocart::drivers::MarkerFileError&) {}
  return 0;
}
