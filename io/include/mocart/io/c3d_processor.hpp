// C3D processor types (the parameter section's 4th byte: 84 Intel, 85 DEC, 86 SGI/MIPS) and a pure converter
// between them: bytes in, bytes out, no files. ezc3d 1.7.2 refuses MIPS files ("MIPS processor type not supported
// yet"), so readC3d (marker_file_io.cpp) rewrites every non-Intel image as an Intel one before ezc3d reads it.
//
// What is converted (C3D.org, "The C3D file format: a technical user guide"):
//  - the header (block 1): every 16-bit word swapped or kept, the scale factor, frame rate and the 18 event times as
//    floats; the parameter-block byte, the 0x50 key, the event display flags and labels as bytes;
//  - the parameter section (the blocks the header points at, their count from the section's 3rd byte): every
//    group and parameter record walked by its next-offset: name length, id and names as bytes, the offset word,
//    the type and dimension bytes, values by type (char and byte as is, int16 swapped, float converted), the
//    description; the processor byte set to the target's;
//  - the data section (the header's data block to the end of the image): per frame POINT:USED x 4 words and
//    the analog words, int16 or float by the sign of POINT:SCALE (the residual/camera word too: an int16 in an
//    integer file, an integer-valued float in a float file); a partial frame at the end word by word.
// Bytes outside these (the gap between the sections, an obsolete label/range block) are copied unchanged and
// counted in the report. MIPS <-> Intel is exact both ways (swaps); DEC -> IEEE is exact for every DEC value
// of magnitude 2^-126 or more (value = IEEE reading of the word-swapped bits / 4; the two smallest DEC exponents
// become IEEE denormals, rounded); IEEE -> DEC throws for values DEC cannot hold (NaN, infinities, |x| >= 2^127)
// and flushes values below DEC's smallest (2^-128) to 0 (counted).
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace mocart::io::c3d {

enum class Processor : uint8_t { kIntel = 84, kDec = 85, kMips = 86 };

/// "Intel", "DEC", "SGI/MIPS".
const char* processorName(Processor p);

/// A malformed image: what was expected, at which byte offset.
class C3dFormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The processor type of a C3D image (the header's parameter block, the section's 4th byte). Throws
/// C3dFormatError if the image is not a C3D file (too short, no 0x50 key, an unknown processor byte).
Processor detectProcessor(const uint8_t* data, size_t size);
Processor detectProcessor(const std::vector<uint8_t>& image);

/// What a conversion did (mocart-c3d to-intel prints it).
struct ConversionReport {
  Processor from = Processor::kIntel;
  Processor to = Processor::kIntel;
  size_t groups = 0;
  size_t parameters = 0;
  size_t parameter_values = 0;     ///< int16 and float values converted in the parameter section
  bool float_data = false;         ///< POINT:SCALE < 0
  size_t points_per_frame = 0;     ///< POINT:USED (the header's word 2 if there is none)
  size_t analog_per_frame = 0;     ///< analog words per frame (the header's word 3)
  double point_scale = 0;          ///< POINT:SCALE (the header's scale factor if there is none)
  size_t data_offset = 0;          ///< the data section's first byte
  size_t frames = 0;               ///< whole frames in the data section
  size_t first_frame = 0;          ///< the first frame's number (TRIAL:ACTUAL_START_FIELD, else the header's)
  size_t declared_frames = 0;      ///< the frames the file says it holds (the header, TRIAL, POINT: see below)
  std::string frames_from;         ///< where declared_frames is from ("the header", "POINT:FRAMES", ...)
  size_t data_words = 0;           ///< data words converted (whole frames and the partial frame at the end)
  size_t bytes_unchanged = 0;      ///< bytes outside the header, parameter and data sections, copied as they are
  size_t dec_flushed = 0;          ///< IEEE -> DEC only: denormals too small for DEC, written as 0
  size_t offsets_repaired = 0;     ///< next-offsets past the parameter section written as the record's own length
  std::vector<std::string> notes;  ///< disagreements the conversion resolved (header vs parameters), for the user
};

/// The image rewritten for the target processor (same size, same layout). Identity copy if it already is. Throws
/// C3dFormatError (offset, what was expected) on a malformed image or a value the target cannot hold.
std::vector<uint8_t> convert(const std::vector<uint8_t>& image, Processor target, ConversionReport* report = nullptr);
inline std::vector<uint8_t> toIntel(const std::vector<uint8_t>& image, ConversionReport* report = nullptr) {
  return convert(image, Processor::kIntel, report);
}

/// The frames to read: those declared that the data section holds whole. The declared count (C3D.org, "The C3D
/// file format"): the header's first and last frame (16-bit: at most 65535 frames), overridden by the first of
/// TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD (each two 16-bit words, low first), POINT:LONG_FRAMES and POINT:FRAMES
/// (a float or a 16-bit unsigned integer) that declares at least the header's count.
inline size_t framesToRead(const ConversionReport& r) {
  return r.frames < r.declared_frames ? r.frames : r.declared_frames;
}

/// Point `point` of whole frame `frame` of an Intel image, as convert() reported its layout: x, y, z in the file's
/// units (an int16 file's words times POINT:SCALE) and the 4th word as pointMeta gives it.
struct PointSample {
  double x = 0, y = 0, z = 0;
  int32_t meta = -1;
};
PointSample pointAt(const std::vector<uint8_t>& intel, const ConversionReport& layout, size_t frame, size_t point);

/// The Intel image as ezc3d 1.7.2 can read its parameters: its parameter records one after another from block 2
/// (ezc3d refuses a record that does not start where the one before it ends: "The format is not standard", yet
/// the format places a record where its next-offset points), POINT:FRAMES a float made an int16 (ezc3d refuses
/// a float there: "FRAMES parameter is not an INT"; its value then no more than 32767), and no data section (the
/// points are read from the Intel image: pointAt, framesToRead; ezc3d would read the header's or POINT:FRAMES'
/// count, or to the end of the file, padding included, when that is 65535). Header, records and values otherwise
/// as they are. Throws C3dFormatError if the image is not an Intel one.
std::vector<uint8_t> forEzc3d(const std::vector<uint8_t>& intel);

/// The 4th word of point `point` in whole frame `frame` of an Intel image, as convert() reported its layout: the
/// signed 16-bit integer it holds (a float file's 4th value, rounded; -1 if negative). Negative: not a valid point;
/// otherwise its low byte is the residual / |POINT:SCALE| and its high byte the camera mask (c3d.org, "3D Data -
/// Integer Format": the camera bits are the high byte, the sign bit the residual's). Throws C3dFormatError past the
/// whole frames.
int32_t pointMeta(const std::vector<uint8_t>& intel, const ConversionReport& layout, size_t frame, size_t point);

/// DEC F-float (as the 32 bits a little-endian read gives) to IEEE single and back. decToIeee: exponent 0 is 0
/// (with the sign bit set, DEC's reserved operand: NaN). ieeeToDec: throws C3dFormatError for NaN, infinities
/// and |x| >= 2^127; values below DEC's smallest (2^-128) become 0 and set *flushed.
float decToIeee(uint32_t dec_bits);
uint32_t ieeeToDec(float value, bool* flushed = nullptr);

}  // namespace mocart::io::c3d
