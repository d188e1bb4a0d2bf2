// The C3D processor-type converter (c3d_processor.hpp): one walk over the image in the source's byte order, every
// field written in the target's.
#include "mocart/io/c3d_processor.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>

namespace mocart::io::c3d {

namespace {
constexpr size_t kBlock = 512;
constexpr uint8_t kKey = 0x50;

std::string at(size_t offset) { return "byte " + std::to_string(offset); }

bool bigEndian(Processor p) { return p == Processor::kMips; }

/// Reads and writes the fields of one image in one processor's encoding.
class Codec {
 public:
  Codec(Processor src, Processor dst, const std::vector<uint8_t>& in, std::vector<uint8_t>& out, ConversionReport& rep)
      : src_(src), dst_(dst), in_(in), out_(out), rep_(rep) {}

  uint16_t u16(size_t o) const {
    need(o, 2, "a 16-bit word");
    return bigEndian(src_) ? static_cast<uint16_t>(in_[o] << 8 | in_[o + 1])
                           : static_cast<uint16_t>(in_[o] | in_[o + 1] << 8);
  }
  int16_t i16(size_t o) const { return static_cast<int16_t>(u16(o)); }
  uint32_t u32(size_t o) const {
    need(o, 4, "a 32-bit float");
    return bigEndian(src_) ? (uint32_t{in_[o]} << 24 | uint32_t{in_[o + 1]} << 16 | uint32_t{in_[o + 2]} << 8 |
                              uint32_t{in_[o + 3]})
                           : (uint32_t{in_[o]} | uint32_t{in_[o + 1]} << 8 | uint32_t{in_[o + 2]} << 16 |
                              uint32_t{in_[o + 3]} << 24);
  }
  float f32(size_t o) const {
    const uint32_t b = u32(o);
    if (src_ == Processor::kDec) return decToIeee(b);
    float f;
    std::memcpy(&f, &b, 4);
    return f;
  }

  void word(size_t o) { put16(o, u16(o)); }
  /// A 16-bit word written in the target's byte order.
  void put16(size_t o, uint16_t v) {
    if (bigEndian(dst_)) {
      out_[o] = static_cast<uint8_t>(v >> 8);
      out_[o + 1] = static_cast<uint8_t>(v);
    } else {
      out_[o] = static_cast<uint8_t>(v);
      out_[o + 1] = static_cast<uint8_t>(v >> 8);
    }
  }
  void words(size_t o, size_t n) {
    for (size_t i = 0; i < n; ++i) word(o + 2 * i);
  }
  void real(size_t o) {
    uint32_t b = u32(o);
    if (src_ == Processor::kDec || dst_ == Processor::kDec) {  // through the value; otherwise the bits as they are
      float f = src_ == Processor::kDec ? decToIeee(b) : 0.0f;
      if (src_ != Processor::kDec) std::memcpy(&f, &b, 4);
      if (dst_ == Processor::kDec) {
        bool flushed = false;
        try {
          b = ieeeToDec(f, &flushed);
        } catch (const C3dFormatError& e) {
          throw C3dFormatError(at(o) + ": " + e.what());
        }
        if (flushed) ++rep_.dec_flushed;
      } else {
        std::memcpy(&b, &f, 4);
      }
    }
    if (bigEndian(dst_)) {
      for (int i = 0; i < 4; ++i) out_[o + static_cast<size_t>(i)] = static_cast<uint8_t>(b >> (24 - 8 * i));
    } else {
      for (int i = 0; i < 4; ++i) out_[o + static_cast<size_t>(i)] = static_cast<uint8_t>(b >> (8 * i));
    }
  }
  void reals(size_t o, size_t n) {
    for (size_t i = 0; i < n; ++i) real(o + 4 * i);
  }

  void need(size_t o, size_t n, const char* what) const {
    if (o > in_.size() || in_.size() - o < n) {
      throw C3dFormatError(at(o) + ": expected " + what + ", the file ends at byte " + std::to_string(in_.size()));
    }
  }

 private:
  Processor src_, dst_;
  const std::vector<uint8_t>& in_;
  std::vector<uint8_t>& out_;
  ConversionReport& rep_;
};

struct Param {
  int group = 0;
  std::string name;
  int type = 0;
  size_t values = 0;  ///< offset of the first value
  size_t count = 0;
};

std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

/// A record's name as printable text (for errors and lookups).
std::string name(const std::vector<uint8_t>& in, size_t o, size_t n) {
  std::string s(reinterpret_cast<const char*>(in.data() + o), n);
  for (auto& c : s)
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  return s;
}
}  // namespace

const char* processorName(Processor p) {
  switch (p) {
    case Processor::kIntel: return "Intel";
    case Processor::kDec: return "DEC";
    case Processor::kMips: return "SGI/MIPS";
  }
  return "unknown";
}

Processor detectProcessor(const uint8_t* data, size_t size) {
  if (size < kBlock) {
    throw C3dFormatError("byte 0: expected a 512-byte C3D header, the file has " + std::to_string(size) + " bytes");
  }
  if (data[1] != kKey) {
    throw C3dFormatError("byte 1: expected the C3D key 0x50 (80), found " + std::to_string(data[1]) +
                         ": not a C3D file");
  }
  if (data[0] < 2) {
    throw C3dFormatError("byte 0: expected the parameter section's block (2 or more), found " +
                         std::to_string(data[0]));
  }
  const size_t s = (size_t{data[0]} - 1) * kBlock;
  if (size < s + 4) {
    throw C3dFormatError(at(s) + ": expected the parameter section (block " + std::to_string(data[0]) +
                         "), the file ends at byte " + std::to_string(size));
  }
  const uint8_t p = data[s + 3];
  if (p < 84 || p > 86) {
    throw C3dFormatError(at(s + 3) + ": expected the processor type 84 (Intel), 85 (DEC) or 86 (SGI/MIPS), found " +
                         std::to_string(p));
  }
  return static_cast<Processor>(p);
}

Processor detectProcessor(const std::vector<uint8_t>& image) { return detectProcessor(image.data(), image.size()); }

float decToIeee(uint32_t bits) {
  const uint32_t w0 = bits & 0xFFFFu, w1 = bits >> 16;
  const bool negative = (w0 & 0x8000u) != 0;
  const int e = static_cast<int>((w0 >> 7) & 0xFFu);
  const uint32_t f = (w0 & 0x7Fu) << 16 | w1;
  if (e == 0) return negative ? std::numeric_limits<float>::quiet_NaN() : 0.0f;   // reserved operand, or zero
  const double v = std::ldexp(static_cast<double>(f | 0x800000u), e - 128 - 24);  // 0.1f x 2^(e-128)
  return static_cast<float>(negative ? -v : v);
}

uint32_t ieeeToDec(float value, bool* flushed) {
  if (flushed) *flushed = false;
  if (!std::isfinite(value)) throw C3dFormatError("a NaN or infinite float has no DEC representation");
  if (value == 0.0f) return 0;
  int k = 0;
  const double m = std::frexp(std::fabs(static_cast<double>(value)), &k);  // |value| = m 2^k, m in [0.5, 1)
  const int e = k + 128;
  if (e > 255) throw C3dFormatError("the float " + std::to_string(value) + " is beyond DEC's range (2^127)");
  if (e < 1) {
    if (flushed) *flushed = true;
    return 0;
  }
  const uint32_t frac = static_cast<uint32_t>(std::ldexp(m, 24)) & 0x7FFFFFu;  // 24 bits, hidden bit dropped
  const uint32_t w0 = (value < 0 ? 0x8000u : 0u) | static_cast<uint32_t>(e) << 7 | frac >> 16;
  return w0 | (frac & 0xFFFFu) << 16;
}

namespace {
/// The header's fields the data section's layout depends on.
struct Header {
  size_t points = 0;      ///< points per frame
  size_t analog = 0;      ///< analog words per frame
  size_t data_block = 0;  ///< the data section's first block
  float scale = 0;        ///< the scale factor (negative: float data)
  size_t first = 0;       ///< the first and last frame (16-bit words)
  size_t last = 0;
};

/// The header (block 1). Bytes 0-1 (parameter block, key) stay as they are.
Header convertHeader(Codec& c) {
  c.words(2, 5);     // points, analog words per frame, first frame, last frame, max interpolation gap
  c.real(12);        // scale factor
  c.words(16, 2);    // data block, analog samples per frame
  c.real(20);        // frame rate
  c.words(24, 140);  // reserved (label/range key and block), event-label key, event count, reserved: bytes 24-303
  c.reals(304, 18);  // event times
  c.word(394);       // reserved; display flags (376-393) and labels (396-467) are bytes
  c.words(468, 22);  // reserved
  return Header{c.u16(2), c.u16(4), c.u16(16), c.f32(12), c.u16(6), c.u16(8)};
}

/// The parameter section: where it is and the records it holds.
struct Parameters {
  size_t begin = 0;                   ///< its first byte
  size_t end = 0;                     ///< one past its last block
  std::map<int, std::string> groups;  ///< group id -> name
  std::vector<Param> params;

  /// The parameter with values, or null.
  const Param* find(const char* group, const char* parameter) const {
    for (const auto& p : params) {
      const auto g = groups.find(p.group);
      if (g != groups.end() && g->second == group && p.name == parameter && p.count > 0) return &p;
    }
    return nullptr;
  }
};

/// A parameter record's body (type, dimensions, values; body to body_end) read, its values converted.
Param convertParameter(Codec& c, const std::vector<uint8_t>& in, int id, const std::string& nm, size_t body,
                       size_t body_end, ConversionReport& rep) {
  if (body + 2 > body_end) {
    throw C3dFormatError(at(body) + ": parameter '" + nm +
                         "': expected its type and dimension count, the record "
                         "ends at byte " +
                         std::to_string(body_end));
  }
  const int type = static_cast<int8_t>(in[body]);
  const size_t ndims = in[body + 1];
  if (type != -1 && type != 1 && type != 2 && type != 4) {
    throw C3dFormatError(at(body) + ": parameter '" + nm +
                         "': expected the type -1 (char), 1 (byte), 2 (int16) "
                         "or 4 (float), found " +
                         std::to_string(type));
  }
  if (body + 2 + ndims > body_end) {
    throw C3dFormatError(at(body + 1) + ": parameter '" + nm + "': its " + std::to_string(ndims) +
                         " dimensions run past the record's end (byte " + std::to_string(body_end) + ")");
  }
  const size_t vals = body + 2 + ndims;
  const size_t room = body_end - vals;
  const size_t width = static_cast<size_t>(std::abs(type));
  // The values must fit the record, a scalar (no dimensions) too; the count stops growing past the room (no
  // overflow however many dimensions).
  const bool empty = std::any_of(in.begin() + static_cast<std::ptrdiff_t>(body + 2),
                                 in.begin() + static_cast<std::ptrdiff_t>(vals), [](uint8_t x) { return x == 0; });
  size_t count = empty ? 0 : 1;
  size_t k = 0;
  for (; k < ndims && !empty && count * width <= room; ++k) count *= in[body + 2 + k];
  if (count * width > room) {
    throw C3dFormatError(at(vals) + ": parameter '" + nm + "': its dimensions need " + std::to_string(count * width) +
                         (k < ndims ? " or more" : "") + " bytes of values, the record has " + std::to_string(room));
  }
  if (type == 2) c.words(vals, count);
  if (type == 4) c.reals(vals, count);
  if (type == 2 || type == 4) rep.parameter_values += count;
  return Param{id, nm, type, vals, count};
}

/// The next-offset a record's own fields give (from its offset word at off_pos: the word, then a group's description
/// or a parameter's type, dimensions, values and description), or 0 if they run past the section's end e.
size_t ownLength(const std::vector<uint8_t>& in, size_t off_pos, bool group, size_t e) {
  size_t o = off_pos + 2;
  if (!group) {
    if (o + 2 > e) return 0;
    const size_t width = static_cast<size_t>(std::abs(static_cast<int8_t>(in[o])));
    const size_t ndims = in[o + 1];
    o += 2;
    if (ndims > 7 || o + ndims > e) return 0;  // the standard allows 7 dimensions: 255^7 x 4 fits 64 bits
    size_t count = 1;
    for (size_t k = 0; k < ndims; ++k) count *= in[o + k];
    o += ndims;
    if (count * width > e - o) return 0;
    o += count * width;
  }
  if (o + 1 > e) return 0;
  o += 1 + in[o];  // the description's length and text
  return o > e ? 0 : o - off_pos;
}

/// The group or parameter record at pos, converted and added to ps. Returns the next record's offset, or 0 after
/// the last record.
size_t convertRecord(Codec& c, const std::vector<uint8_t>& in, size_t pos, Parameters& ps, ConversionReport& rep) {
  const size_t e = ps.end;
  const int name_len = static_cast<int8_t>(in[pos]);
  const int id = static_cast<int8_t>(in[pos + 1]);
  if (name_len == 0 || id == 0) return 0;  // the end of the parameters
  const size_t n = static_cast<size_t>(std::abs(name_len));
  const size_t off_pos = pos + 2 + n;
  if (off_pos + 2 > e) {
    throw C3dFormatError(at(pos) + ": a record's name (" + std::to_string(n) +
                         " bytes) and next-offset run past the parameter section's end (byte " + std::to_string(e) +
                         ")");
  }
  const std::string nm = upper(name(in, pos + 2, n));
  size_t off = c.u16(off_pos);
  c.word(off_pos);
  const size_t body = off_pos + 2;
  if (off != 0 && (off < 2 || off_pos + off > e)) {
    // Past the section: some writers stored the last record's next-offset in the other byte order (Sample02's
    // SGI file: POINT:LABELS). The record's own length, from its fields, is the offset it meant if it fits.
    const size_t own = ownLength(in, off_pos, id < 0, e);
    if (own == 0) {
      throw C3dFormatError(at(off_pos) + ": record '" + nm + "': expected a next-offset from 2 to " +
                           std::to_string(e - off_pos) + " (within the parameter section), found " +
                           std::to_string(off));
    }
    rep.notes.push_back(at(off_pos) + ": record '" + nm + "': next-offset " + std::to_string(off) +
                        " runs past the parameter section (byte " + std::to_string(e) + "); its fields take " +
                        std::to_string(own) + " bytes: read and written as " + std::to_string(own));
    off = own;
    c.put16(off_pos, static_cast<uint16_t>(own));
    ++rep.offsets_repaired;
  }
  const size_t body_end = off == 0 ? e : off_pos + off;
  if (id < 0) {
    ++rep.groups;
    ps.groups[-id] = nm;
  } else {
    ++rep.parameters;
    ps.params.push_back(convertParameter(c, in, id, nm, body, body_end, rep));
  }
  return off == 0 ? 0 : body_end;
}

/// The parameter section (the blocks the header points at), every record walked by its next-offset; the processor
/// byte set to the target's.
Parameters convertParameters(Codec& c, const std::vector<uint8_t>& in, std::vector<uint8_t>& out, Processor target,
                             ConversionReport& rep) {
  Parameters ps;
  const size_t s = (size_t{in[0]} - 1) * kBlock;
  const size_t nblocks = in[s + 2];
  if (nblocks == 0) throw C3dFormatError(at(s + 2) + ": expected the number of parameter blocks (1 or more), found 0");
  const size_t e = s + nblocks * kBlock;
  if (e > in.size()) {
    throw C3dFormatError(at(s + 2) + ": the parameter section of " + std::to_string(nblocks) + " blocks ends at byte " +
                         std::to_string(e) + ", past the end of the file (" + std::to_string(in.size()) + " bytes)");
  }
  out[s + 3] = static_cast<uint8_t>(target);
  ps.begin = s;
  ps.end = e;
  for (size_t pos = s + 4; pos != 0 && pos + 2 <= e;) pos = convertRecord(c, in, pos, ps, rep);
  return ps;
}

/// What the data section's layout depends on: the data's format (POINT:SCALE over the header's), the counts per
/// frame, and where the parameters disagree with the header (the header wins).
void noteLayout(const Codec& c, const Parameters& ps, const Header& h, ConversionReport& rep) {
  double scale = h.scale;
  if (const Param* p = ps.find("POINT", "SCALE"); p && p->type == 4) {
    scale = c.f32(p->values);
  } else if (p && p->type == 2) {
    scale = c.i16(p->values);
  }
  rep.float_data = scale < 0;
  rep.point_scale = scale;
  rep.points_per_frame = h.points;
  // POINT:USED over the header's count, as ezc3d and the c3d package read the data.
  if (const Param* p = ps.find("POINT", "USED"); p && p->type == 2 && c.u16(p->values) != h.points) {
    rep.notes.push_back("POINT:USED is " + std::to_string(c.u16(p->values)) + ", the header's point count " +
                        std::to_string(h.points) + ": the data read by POINT:USED");
    rep.points_per_frame = c.u16(p->values);
  }
  if (const Param* p = ps.find("POINT", "DATA_START"); p && p->type == 2 && c.u16(p->values) != h.data_block) {
    rep.notes.push_back("POINT:DATA_START is " + std::to_string(c.u16(p->values)) + ", the header's data block " +
                        std::to_string(h.data_block) + ": the data converted from the header's");
  }
  rep.analog_per_frame = h.analog;
}

/// A frame number or count in a parameter: a float's value, a 16-bit word unsigned, two words as low + 65536 x high
/// (two: true); -1 if absent or not a count.
long long frameParam(const Codec& c, const Param* p, bool two) {
  if (!p) return -1;
  if (p->type == 4) {
    const float v = c.f32(p->values);
    return v >= 0 && v < 4.0e12f ? static_cast<long long>(v) : -1;
  }
  if (p->type != 2) return -1;
  if (!two) return c.u16(p->values);
  return p->count < 2 ? -1 : c.u16(p->values) + 65536LL * c.u16(p->values + 2);
}

/// The frames the file declares (framesToRead in c3d_processor.hpp): the header's count, or the first parameter
/// that declares at least as many (the header's 16-bit last frame saturates at 65535).
void declareFrames(const Codec& c, const Parameters& ps, const Header& h, ConversionReport& rep) {
  const size_t header_count = h.last >= h.first && h.last > 0 ? h.last - h.first + 1 : 0;
  rep.first_frame = h.first;
  rep.declared_frames = header_count;
  rep.frames_from = "the header";
  const long long start = frameParam(c, ps.find("TRIAL", "ACTUAL_START_FIELD"), true);
  const long long end = frameParam(c, ps.find("TRIAL", "ACTUAL_END_FIELD"), true);
  const long long actual = start >= 0 && end >= start ? end - start + 1 : -1;
  const std::pair<const char*, long long> counts[] = {
      {"TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD", actual},
      {"POINT:LONG_FRAMES", frameParam(c, ps.find("POINT", "LONG_FRAMES"), false)},
      {"POINT:FRAMES", frameParam(c, ps.find("POINT", "FRAMES"), false)}};
  for (const auto& [from, n] : counts) {
    if (n <= 0 || static_cast<size_t>(n) < header_count) continue;
    rep.declared_frames = static_cast<size_t>(n);
    rep.frames_from = from;
    if (n == actual) rep.first_frame = static_cast<size_t>(start);
    break;
  }
}

/// Where the data section's whole frames and the declared ones disagree (beyond the last block's padding).
void noteFrames(ConversionReport& rep, size_t frame_bytes) {
  const std::string declared = std::to_string(rep.declared_frames) + " frames declared (" + rep.frames_from + ")";
  if (rep.frames < rep.declared_frames) {
    rep.notes.push_back(declared + ", the data section holds " + std::to_string(rep.frames) +
                        " whole frames: those read");
  } else if ((rep.frames - rep.declared_frames) * frame_bytes >= kBlock) {
    rep.notes.push_back(declared + ", the data section holds " + std::to_string(rep.frames) +
                        " whole frames: the frames past the declared ones ignored");
  }
}

/// The data section (the header's data block to the end of the image): whole frames and the partial frame at the
/// end, word by word. Returns its first byte.
size_t convertData(Codec& c, const Header& h, size_t params_end, size_t size, ConversionReport& rep) {
  if (h.data_block < 2) {
    throw C3dFormatError("byte 16: expected the data section's block (2 or more), found " +
                         std::to_string(h.data_block));
  }
  const size_t d = (h.data_block - 1) * kBlock;
  if (d < params_end) {
    throw C3dFormatError("byte 16: the data section (block " + std::to_string(h.data_block) +
                         ") starts before the parameter section's end (block " +
                         std::to_string(params_end / kBlock + 1) + ")");
  }
  if (d > size) {
    throw C3dFormatError("byte 16: the data section (block " + std::to_string(h.data_block) + ", byte " +
                         std::to_string(d) + ") starts past the end of the file (" + std::to_string(size) + " bytes)");
  }
  rep.data_offset = d;
  const size_t wsize = rep.float_data ? 4 : 2;
  const size_t frame_words = 4 * rep.points_per_frame + h.analog;
  const size_t total_words = (size - d) / wsize;
  rep.frames = frame_words == 0 ? 0 : total_words / frame_words;
  rep.data_words = frame_words == 0 ? 0 : total_words;
  noteFrames(rep, frame_words * wsize);
  for (size_t w = 0; w < rep.data_words; ++w) {
    const size_t o = d + w * wsize;
    if (rep.float_data) {
      c.real(o);
    } else {
      c.word(o);
    }
  }
  return d;
}
}  // namespace

namespace {
int16_t le16(const std::vector<uint8_t>& b, size_t o) { return static_cast<int16_t>(b[o] | b[o + 1] << 8); }
float le32f(const std::vector<uint8_t>& b, size_t o) {
  const uint32_t u = uint32_t{b[o]} | uint32_t{b[o + 1]} << 8 | uint32_t{b[o + 2]} << 16 | uint32_t{b[o + 3]} << 24;
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
}  // namespace

PointSample pointAt(const std::vector<uint8_t>& intel, const ConversionReport& l, size_t frame, size_t point) {
  if (frame >= l.frames || point >= l.points_per_frame) {
    throw C3dFormatError("point " + std::to_string(point) + " of frame " + std::to_string(frame) + ": the data has " +
                         std::to_string(l.frames) + " whole frames of " + std::to_string(l.points_per_frame) +
                         " points");
  }
  const size_t wsize = l.float_data ? 4 : 2;
  const size_t o = l.data_offset + ((4 * l.points_per_frame + l.analog_per_frame) * frame + 4 * point) * wsize;
  if (o + 4 * wsize > intel.size()) {
    throw C3dFormatError(at(o) + ": the file ends at byte " + std::to_string(intel.size()));
  }
  PointSample s;
  if (!l.float_data) {
    s.x = le16(intel, o) * l.point_scale;
    s.y = le16(intel, o + 2) * l.point_scale;
    s.z = le16(intel, o + 4) * l.point_scale;
    s.meta = le16(intel, o + 6);
    return s;
  }
  s.x = le32f(intel, o);
  s.y = le32f(intel, o + 4);
  s.z = le32f(intel, o + 8);
  const float f = le32f(intel, o + 12);
  // Negative (or NaN): not a valid point. A float file's 4th value is the integer the int16 word would hold.
  s.meta = !(f >= 0.0f) ? -1 : f < 32768.0f ? static_cast<int32_t>(std::lround(f)) : 32767;
  return s;
}

int32_t pointMeta(const std::vector<uint8_t>& intel, const ConversionReport& l, size_t frame, size_t point) {
  return pointAt(intel, l, frame, point).meta;
}

namespace {
/// A record of an Intel image's parameter section: where it starts, its name's length, its id, its name (upper
/// case), where its next-offset word is and the length it takes (from that word: its own fields).
struct RecordAt {
  size_t pos = 0, name_len = 0, off_pos = 0, length = 0;
  int id = 0;
  std::string name;
};

/// The records of the Intel image's parameter section s..e, walked by their next-offsets.
std::vector<RecordAt> records(const std::vector<uint8_t>& in, size_t s, size_t e) {
  std::vector<RecordAt> rs;
  for (size_t pos = s + 4; pos + 2 <= e;) {
    RecordAt r;
    r.pos = pos;
    r.name_len = static_cast<size_t>(std::abs(static_cast<int8_t>(in[pos])));
    r.id = static_cast<int8_t>(in[pos + 1]);
    if (r.name_len == 0 || r.id == 0) break;
    r.off_pos = pos + 2 + r.name_len;
    if (r.off_pos + 2 > e) throw C3dFormatError(at(pos) + ": a record runs past the parameter section");
    r.name = upper(name(in, pos + 2, r.name_len));
    const size_t off = static_cast<size_t>(in[r.off_pos] | in[r.off_pos + 1] << 8);
    const size_t own = ownLength(in, r.off_pos, r.id < 0, e);
    if (off == 1 || (own == 0 && (off == 0 || r.off_pos + off > e))) {
      throw C3dFormatError(at(r.off_pos) + ": record '" + r.name + "': its fields run past the parameter section");
    }
    // Its own fields, or up to the next record if they would overlap it.
    r.length = own == 0 ? off : off == 0 ? own : std::min(own, off);
    rs.push_back(r);
    if (off == 0) break;
    pos = r.off_pos + off;
  }
  return rs;
}

/// The record's bytes from its offset word on, with the next-offset of its length. POINT:FRAMES as a float is
/// made an int16 (no dimensions) of its value, at most 32767.
std::vector<uint8_t> recordBody(const std::vector<uint8_t>& in, const RecordAt& r, bool frames) {
  std::vector<uint8_t> b(in.begin() + static_cast<std::ptrdiff_t>(r.off_pos),
                         in.begin() + static_cast<std::ptrdiff_t>(r.off_pos + r.length));
  if (frames && b.size() >= 4 && static_cast<int8_t>(b[2]) == 4 && b[3] == 0 && b.size() >= 9) {
    const float v = le32f(b, 4);
    const int16_t n = static_cast<int16_t>(v >= 0 && v < 32767 ? static_cast<int>(v) : 32767);
    std::vector<uint8_t> nb = {0, 0, 2, 0, static_cast<uint8_t>(n), static_cast<uint8_t>(n >> 8)};
    nb.insert(nb.end(), b.begin() + 8, b.end());  // the description
    b = std::move(nb);
  }
  b[0] = static_cast<uint8_t>(b.size());
  b[1] = static_cast<uint8_t>(b.size() >> 8);
  return b;
}
}  // namespace

std::vector<uint8_t> forEzc3d(const std::vector<uint8_t>& in) {
  if (detectProcessor(in) != Processor::kIntel) throw C3dFormatError("byte 0: forEzc3d takes an Intel image");
  const size_t s = (size_t{in[0]} - 1) * kBlock;
  const size_t nblocks = in[s + 2];
  const size_t e = s + nblocks * kBlock;
  if (nblocks == 0 || e > in.size()) {
    throw C3dFormatError(at(s + 2) + ": the parameter section of " + std::to_string(nblocks) + " blocks");
  }
  const std::vector<RecordAt> rs = records(in, s, e);
  std::map<int, std::string> groups;
  for (const auto& r : rs)
    if (r.id < 0) groups[-r.id] = r.name;
  std::vector<uint8_t> out(in.begin(), in.begin() + kBlock);
  out[0] = 2;
  out.insert(out.end(), in.begin() + static_cast<std::ptrdiff_t>(s), in.begin() + static_cast<std::ptrdiff_t>(s + 4));
  for (const auto& r : rs) {
    const auto g = groups.find(r.id);
    const bool frames = r.id > 0 && g != groups.end() && g->second == "POINT" && r.name == "FRAMES";
    out.insert(out.end(), in.begin() + static_cast<std::ptrdiff_t>(r.pos),
               in.begin() + static_cast<std::ptrdiff_t>(r.off_pos));
    const auto body = recordBody(in, r, frames);
    out.insert(out.end(), body.begin(), body.end());
  }
  // Zeros to the section's end: a zero name length ends the records (a block more if they fill the section).
  const size_t blocks = out.size() + 2 > kBlock + nblocks * kBlock && nblocks < 255 ? nblocks + 1 : nblocks;
  out.resize(kBlock + blocks * kBlock, 0);
  out[kBlock + 2] = static_cast<uint8_t>(blocks);
  const size_t data_block = 2 + blocks;  // the end of the image: no data
  out[16] = static_cast<uint8_t>(data_block);
  out[17] = static_cast<uint8_t>(data_block >> 8);
  return out;
}

std::vector<uint8_t> convert(const std::vector<uint8_t>& in, Processor target, ConversionReport* report) {
  ConversionReport local;
  ConversionReport& rep = report ? *report : local;
  rep = ConversionReport{};
  rep.from = detectProcessor(in);
  rep.to = target;
  std::vector<uint8_t> out = in;
  Codec c(rep.from, target, in, out, rep);
  const Header h = convertHeader(c);
  const Parameters ps = convertParameters(c, in, out, target, rep);
  noteLayout(c, ps, h, rep);
  declareFrames(c, ps, h, rep);
  const size_t d = convertData(c, h, ps.end, in.size(), rep);
  // Everything else as it is: between the header and the parameters, between the parameters and the data, the odd
  // bytes at the end.
  rep.bytes_unchanged =
      (ps.begin - kBlock) + (d - ps.end) + (in.size() - d - rep.data_words * (rep.float_data ? 4 : 2));
  return out;
}

}  // namespace mocart::io::c3d
