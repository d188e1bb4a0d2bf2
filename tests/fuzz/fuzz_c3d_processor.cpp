// The C3D processor-type converter (io/include/mocart/io/c3d_processor.hpp: DEC and SGI/MIPS images rewritten as Intel,
// before ezc3d reads them) on an arbitrary image. Byte 0 picks the target (0 Intel, 1 DEC, 2 SGI/MIPS), the rest is
// the image. Only C3dFormatError may escape; a converted image has the input's size and the target's processor;
// between Intel and MIPS (pure byte swaps) converting back gives the input exactly (with its repaired next-offsets);
// an Intel result packed for ezc3d (forEzc3d) is whole blocks.
#include "fuzz_input.hpp"
#include "mocart/io/c3d_processor.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace c3d = mocart::io::c3d;
  mocart::fuzz::Input in(data, size);
  const uint8_t pick = in.u8();
  const c3d::Processor target = pick % 3 == 0   ? c3d::Processor::kIntel
                                : pick % 3 == 1 ? c3d::Processor::kDec
                                                : c3d::Processor::kMips;
  const std::vector<uint8_t> image = in.rest();
  try {
    c3d::ConversionReport rep;
    const std::vector<uint8_t> out = c3d::convert(image, target, &rep);
    FUZZ_CHECK(out.size() == image.size());
    FUZZ_CHECK(c3d::detectProcessor(out) == target);
    FUZZ_CHECK(rep.frames * (4 * rep.points_per_frame + rep.analog_per_frame) <= rep.data_words);
    // A repaired next-offset (c3d_processor.hpp) is written as the record's own length: converting back then gives
    // the input with that repair, in its own byte order, and needs no repair itself.
    const std::vector<uint8_t> repaired = rep.offsets_repaired ? c3d::convert(image, rep.from) : image;
    if (rep.from != c3d::Processor::kDec && target != c3d::Processor::kDec) {
      c3d::ConversionReport back;
      FUZZ_CHECK(c3d::convert(out, rep.from, &back) == repaired);
      FUZZ_CHECK(back.offsets_repaired == 0);
    }
    if (target == rep.from && target != c3d::Processor::kDec) FUZZ_CHECK(out == repaired);
    // What ezc3d is given (the parameters packed, no data): whole blocks, header and parameter section.
    if (target == c3d::Processor::kIntel) {
      const std::vector<uint8_t> packed = c3d::forEzc3d(out);
      FUZZ_CHECK(packed.size() % 512 == 0 && packed.size() >= 1024 && packed[0] == 2);
    }
  } catch (const c3d::C3dFormatError&) {}
  return 0;
}
