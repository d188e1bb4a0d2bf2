// The C3D processor-type converter (io/include/mocart/io/c3d_processor.hpp) on small hand-made images (an int16-format
// and a float-format file, Intel, re-encoded as SGI/MIPS and DEC), its DEC float arithmetic and its errors; and readC3d
// on the Qualisys file converted to MIPS and DEC (by this converter: the independent writer and reader are in
// tests/integration/c3d_processors.sh).
#include "../fuzz/c3d_images.hpp"
#include "mocart/io/c3d_processor.hpp"
#include "mocart/io/marker_files.hpp"

#include <ezc3d/ezc3d_all.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>

namespace {
using namespace mocart::drivers;
namespace c3d = mocart::io::c3d;
using c3d::C3dFormatError;
using c3d::Processor;
using Bytes = std::vector<uint8_t>;
using namespace mocart::fuzz::c3d_images;
constexpr uint32_t kDecOne = 0x00004080;  // 1.0 as a VAX F-float (the 32 bits a little-endian read gives)

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("mocart-test-" + std::to_string(::getpid()) + "-" + name)).string();
}
std::string writeTemp(const Bytes& b, const std::string& name) {
  const std::string p = tempPath(name);
  std::ofstream(p, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  return p;
}
Bytes readFile(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

template <typename Fn>
std::string errorOf(Fn&& fn) {
  try {
    fn();
  } catch (const C3dFormatError& e) {
    return e.what();
  }
  return "(no error)";
}

void expectSameReading(const MarkerFile& a, const MarkerFile& b) {
  EXPECT_EQ(a.rate_hz, b.rate_hz);
  EXPECT_EQ(a.units, b.units);
  EXPECT_EQ(a.labels, b.labels);
  ASSERT_EQ(a.frames_m.size(), b.frames_m.size());
  size_t differing = 0, seen = 0;
  for (size_t i = 0; i < a.frames_m.size(); ++i) {
    for (size_t m = 0; m < a.frames_m[i].size(); ++m) {
      const auto &p = a.frames_m[i][m], &q = b.frames_m[i][m];
      const bool same_nan = std::isnan(p.x()) && std::isnan(q.x());
      if (!same_nan && (p != q || a.residuals_m[i][m] != b.residuals_m[i][m])) ++differing;
      if (!std::isnan(p.x())) ++seen;
    }
  }
  EXPECT_EQ(differing, 0u) << "of " << seen << " seen samples";
  ASSERT_EQ(a.events.size(), b.events.size());
  for (size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].time_s, b.events[i].time_s);
    EXPECT_EQ(a.events[i].label, b.events[i].label);
    EXPECT_EQ(a.events[i].context, b.events[i].context);
  }
}
}  // namespace

TEST(C3dProcessor, DecFloatsAreIeeeOverFourWithTheirWordsSwapped) {
  EXPECT_EQ(c3d::ieeeToDec(1.0f), kDecOne);
  EXPECT_EQ(c3d::decToIeee(kDecOne), 1.0f);
  EXPECT_EQ(c3d::ieeeToDec(-1.0f), kDecOne | 0x8000u);
  EXPECT_EQ(c3d::ieeeToDec(0.0f), 0u);
  EXPECT_EQ(c3d::ieeeToDec(-0.0f), 0u);  // DEC has one zero: the sign bit with exponent 0 is the reserved operand
  EXPECT_EQ(c3d::decToIeee(0), 0.0f);
  EXPECT_TRUE(std::isnan(c3d::decToIeee(0x8000u)));
  // Every normal float DEC can hold goes there and back exactly.
  for (const float v : {1.5f, -0.07623225f, 200.0f, 1e-30f, 3.0e-38f, 1.7e38f, -123456.789f, 1.0f / 3.0f}) {
    EXPECT_EQ(c3d::decToIeee(c3d::ieeeToDec(v)), v) << v;
  }
  const float dec_max = std::ldexp(1.0f - std::ldexp(1.0f, -24), 127);  // 0.111...1 x 2^127
  EXPECT_EQ(c3d::decToIeee(0xFFFF7FFFu), dec_max);
  EXPECT_NE(errorOf([] { c3d::ieeeToDec(std::ldexp(1.0f, 127)); }).find("beyond DEC's range"), std::string::npos);
  EXPECT_NE(errorOf([] { c3d::ieeeToDec(std::numeric_limits<float>::quiet_NaN()); }).find("NaN"), std::string::npos);
  bool flushed = false;
  EXPECT_EQ(c3d::ieeeToDec(std::ldexp(1.0f, -130), &flushed), 0u);  // below DEC's 2^-128
  EXPECT_TRUE(flushed);
  EXPECT_EQ(c3d::decToIeee(c3d::ieeeToDec(std::ldexp(1.0f, -128))), std::ldexp(1.0f, -128));
}

TEST(C3dProcessor, IntFormatImageToMipsSwapsEveryWordAndComesBack) {
  const Bytes intel = makeIntel(false);
  EXPECT_EQ(c3d::detectProcessor(intel), Processor::kIntel);
  c3d::ConversionReport rep;
  const Bytes mips = c3d::convert(intel, Processor::kMips, &rep);
  ASSERT_EQ(mips.size(), intel.size());
  EXPECT_EQ(c3d::detectProcessor(mips), Processor::kMips);
  EXPECT_EQ(mips[kParams + 3], 86);
  // Header: the point count word big-endian, the bytes (block, key, labels) as they were, floats reversed.
  EXPECT_EQ(mips[2], 0);
  EXPECT_EQ(mips[3], kPoints);
  EXPECT_EQ(mips[0], 2);
  EXPECT_EQ(mips[1], 0x50);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(&mips[396]), 4), "LHS ");
  for (int i = 0; i < 4; ++i) EXPECT_EQ(mips[20 + i], intel[23 - i]) << "frame rate byte " << i;
  for (int i = 0; i < 4; ++i) EXPECT_EQ(mips[304 + i], intel[307 - i]) << "event time byte " << i;
  // Data: the first x (100) and the camera/residual word (0x0307) big-endian.
  EXPECT_EQ(mips[kData], 0);
  EXPECT_EQ(mips[kData + 1], 100);
  EXPECT_EQ(mips[kData + 6], 0x03);
  EXPECT_EQ(mips[kData + 7], 7);
  EXPECT_FALSE(rep.float_data);
  EXPECT_EQ(rep.from, Processor::kIntel);
  EXPECT_EQ(rep.groups, 2u);
  EXPECT_EQ(rep.parameters, 13u);
  EXPECT_EQ(rep.points_per_frame, static_cast<size_t>(kPoints));
  EXPECT_EQ(rep.analog_per_frame, static_cast<size_t>(kAnalogWords));
  // The data section runs to the end of the image: the 3 frames and the zero padding of the last block.
  const size_t frame_words = 4 * kPoints + kAnalogWords;
  EXPECT_EQ(rep.frames, 512 / 2 / frame_words);
  EXPECT_EQ(rep.data_words, 512u / 2);
  EXPECT_TRUE(rep.notes.empty());
  c3d::ConversionReport back_rep;
  EXPECT_EQ(c3d::toIntel(mips, &back_rep), intel);
  EXPECT_EQ(back_rep.from, Processor::kMips);
  EXPECT_EQ(c3d::toIntel(intel), intel);  // Intel stays as it is
}

TEST(C3dProcessor, FloatFormatImageToDecConvertsEveryFloatAndComesBack) {
  const Bytes intel = makeIntel(true);
  c3d::ConversionReport rep;
  const Bytes dec = c3d::convert(intel, Processor::kDec, &rep);
  EXPECT_TRUE(rep.float_data);
  EXPECT_EQ(rep.dec_flushed, 0u);
  EXPECT_EQ(c3d::detectProcessor(dec), Processor::kDec);
  auto u32 = [](const Bytes& b, size_t o) {
    return uint32_t{b[o]} | uint32_t{b[o + 1]} << 8 | uint32_t{b[o + 2]} << 16 | uint32_t{b[o + 3]} << 24;
  };
  EXPECT_EQ(c3d::decToIeee(u32(dec, 20)), kRateHz);
  EXPECT_EQ(c3d::decToIeee(u32(dec, 304)), kEventS);
  EXPECT_EQ(c3d::decToIeee(u32(dec, kData)), 10.0f);  // the first x, 100 x 0.1
  // Integers are little-endian on DEC as on Intel: the point count word is unchanged.
  EXPECT_EQ(dec[2], kPoints);
  EXPECT_EQ(c3d::toIntel(dec), intel);
  // Straight from one foreign processor to the other gives the same image as through Intel.
  const Bytes mips = c3d::convert(intel, Processor::kMips);
  EXPECT_EQ(c3d::convert(mips, Processor::kDec), dec);
  EXPECT_EQ(c3d::convert(dec, Processor::kMips), mips);
}

TEST(C3dProcessor, APartialFrameAtTheEndIsConvertedWordByWord) {
  Bytes intel = makeIntel(false);
  intel.resize(kData + 2 * (4 * kPoints + kAnalogWords) + 5);  // one frame, 2 words and an odd byte
  c3d::ConversionReport rep;
  const Bytes mips = c3d::convert(intel, Processor::kMips, &rep);
  EXPECT_EQ(rep.frames, 1u);
  EXPECT_EQ(rep.data_words, 4 * kPoints + kAnalogWords + 2u);
  EXPECT_EQ(rep.bytes_unchanged, 1u);
  EXPECT_EQ(c3d::toIntel(mips), intel);
}

TEST(C3dProcessor, HeaderAndParameterDisagreementsAreNoted) {
  Image m{makeIntel(false)};
  m.i16(2, kPoints + 1);  // the header says 3 points, POINT:USED 2
  c3d::ConversionReport rep;
  c3d::convert(m.b, Processor::kMips, &rep);
  ASSERT_EQ(rep.notes.size(), 1u);
  EXPECT_NE(rep.notes[0].find("POINT:USED is 2, the header's point count 3"), std::string::npos);
}

TEST(C3dProcessor, ANextOffsetPastTheSectionIsTheRecordsOwnLengthWhenItFits) {
  // As in Sample02's SGI file (its POINT:LABELS): a next-offset in the other byte order. The record's own fields give
  // the offset it meant; the conversion writes that one and says so.
  const Bytes good = makeIntel(false);
  for (const Processor p : {Processor::kIntel, Processor::kMips}) {
    const Bytes image = c3d::convert(good, p);
    const size_t off = kParams + 4 + 2 + 5;  // the first record's (group POINT) next-offset word
    Bytes bad = image;
    std::swap(bad[off], bad[off + 1]);
    c3d::ConversionReport rep;
    EXPECT_EQ(c3d::toIntel(bad, &rep), good) << c3d::processorName(p);
    ASSERT_EQ(rep.notes.size(), 1u);
    EXPECT_NE(rep.notes[0].find("byte 523: record 'POINT': next-offset"), std::string::npos) << rep.notes[0];
    EXPECT_NE(rep.notes[0].find("runs past the parameter section (byte 1024); its fields take"), std::string::npos)
        << rep.notes[0];
  }
}

TEST(C3dProcessor, MalformedImagesAreClearErrors) {
  const Bytes good = makeIntel(false);
  auto withs = [&](std::initializer_list<std::pair<size_t, uint8_t>> changes) {
    Bytes b = good;
    for (const auto& [o, v] : changes) b.at(o) = v;
    return b;
  };
  auto with = [&](size_t o, uint8_t v) { return withs({{o, v}}); };
  struct Case {
    const char* what;
    Bytes image;
    const char* expected;
  };
  const std::vector<Case> cases = {
      {"short", Bytes(good.begin(), good.begin() + 100), "byte 0: expected a 512-byte C3D header, the file has 100"},
      {"no key", with(1, 0x51), "byte 1: expected the C3D key 0x50 (80), found 81"},
      {"parameter block 1", with(0, 1), "byte 0: expected the parameter section's block (2 or more), found 1"},
      {"parameters past the end", with(0, 9), "byte 4096: expected the parameter section (block 9)"},
      {"processor", with(kParams + 3, 99), "byte 515: expected the processor type 84 (Intel), 85 (DEC) or 86"},
      {"no parameter blocks", with(kParams + 2, 0), "expected the number of parameter blocks (1 or more), found 0"},
      {"too many parameter blocks", with(kParams + 2, 7), "the parameter section of 7 blocks ends at byte 4096, past"},
      // A next-offset past the section whose record's own fields do not fit it either (USED: 255 x 255 int16).
      {"next-offset", withs({{kParams + 21, 0x7F}, {kParams + 23, 2}, {kParams + 24, 255}, {kParams + 25, 255}}),
       "byte 532: record 'USED': expected a next-offset from 2 to 492 (within the parameter section), found 32519"},
      {"type", with(kParams + 4 + 2 + 5 + 3 + 2 + 4 + 2, 3), "parameter 'USED': expected the type -1 (char), 1 (byte)"},
      {"dimensions", with(kParams + 4 + 2 + 5 + 3 + 2 + 4 + 3, 1),
       "parameter 'USED': its dimensions need 4 bytes of values, the record has 2"},
      // A scalar float whose record is a byte short (found by fuzzing: its value overlapped the next record).
      {"scalar", with(kParams + 4 + 2 + 5 + 3 + 2 + 4 + 7 + 2 + 5, 7),
       "parameter 'SCALE': its dimensions need 4 bytes of values, the record has 3"},
      {"data block", with(16, 2), "byte 16: the data section (block 2) starts before the parameter section's end"},
      {"data past the end", with(16, 9), "byte 16: the data section (block 9, byte 4096) starts past the end"},
  };
  for (const auto& c : cases) {
    const std::string e = errorOf([&] { c3d::toIntel(c.image); });
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.what << ": " << e;
    EXPECT_EQ(errorOf([&] { c3d::convert(c.image, Processor::kMips); }), e) << c.what;
  }
}

TEST(C3dProcessor, ReadC3dReadsTheQualisysFileAsMipsAndDecExactlyAsIntel) {
  const std::string intel_path = MOCART_TEST_DATA "/c3d/Qualisys.c3d";
  const Bytes intel = readFile(intel_path);
  const MarkerFile ref = readC3d(intel_path);
  ASSERT_EQ(ref.labels.size(), 55u);
  ASSERT_EQ(ref.events.size(), 7u);
  for (const Processor p : {Processor::kMips, Processor::kDec}) {
    c3d::ConversionReport rep;
    const Bytes img = c3d::convert(intel, p, &rep);
    EXPECT_EQ(rep.frames, 340u);
    EXPECT_EQ(rep.dec_flushed, 0u);
    const std::string path = writeTemp(img, p == Processor::kMips ? "mips.c3d" : "dec.c3d");
    SCOPED_TRACE(c3d::processorName(p));
    expectSameReading(ref, readC3d(path));
    if (p == Processor::kMips) {  // why the converter exists: ezc3d refuses the file itself
      std::string why = "(read)";
      try {
        ezc3d::c3d direct(path);
      } catch (const std::exception& e) {
        why = e.what();
      }
      EXPECT_NE(why.find("MIPS"), std::string::npos) << why;
    }
    std::filesystem::remove(path);
  }
  // A file that is not a C3D names itself and what was expected.
  const std::string junk = writeTemp(Bytes(600, 7), "junk.c3d");
  try {
    readC3d(junk);
    ADD_FAILURE() << "junk read";
  } catch (const MarkerFileError& e) {
    EXPECT_NE(std::string(e.what()).find(junk + ": byte 1: expected the C3D key 0x50"), std::string::npos) << e.what();
  }
  std::filesystem::remove(junk);
}

TEST(C3dProcessor, ReadC3dReadsTheHandMadeImagesOfEveryProcessorAlike) {
  for (const bool float_data : {false, true}) {
    const Bytes intel = makeIntel(float_data);
    const std::string ip = writeTemp(intel, "intel.c3d");
    MarkerFile ref;
    try {
      ref = readC3d(ip);
    } catch (const MarkerFileError& e) {
      FAIL() << "ezc3d refuses the hand-made Intel image: " << e.what();
    }
    ASSERT_EQ(ref.frames_m.size(), static_cast<size_t>(kFrames));
    EXPECT_EQ(ref.rate_hz, kRateHz);
    EXPECT_TRUE(std::isnan(ref.frames_m[1][1].x()));   // the unseen marker
    EXPECT_NEAR(ref.frames_m[0][0].x(), 0.010, 1e-9);  // 100 x 0.1 mm
    // The 4th word 0x0307: cameras 3 (its high byte), residual 7 x |POINT:SCALE| (its low byte) = 0.7 mm.
    EXPECT_NEAR(ref.residuals_m[0][0], 0.0007, 1e-9);
    for (const Processor p : {Processor::kMips, Processor::kDec}) {
      const std::string path = writeTemp(c3d::convert(intel, p), "other.c3d");
      SCOPED_TRACE(std::string(c3d::processorName(p)) + (float_data ? " float" : " int16"));
      expectSameReading(ref, readC3d(path));
      std::filesystem::remove(path);
    }
    std::filesystem::remove(ip);
  }
}

TEST(C3dProcessor, TheMarkersAreThePointsUsedNotTheLabels) {
  // The hand-made image has 2 labels (HEEL, TOE). With 1 point used, TOE is a label beyond the points; with 3, the
  // third point has no label and is named *3. Header and POINT:USED agree in both (the data is then cut differently:
  // what is checked here is the markers' names).
  const size_t used = kParams + 4 + 10 + 2 + 4 + 2 + 2;  // POINT:USED's value (group POINT, then USED's record)
  for (const int points : {1, 3}) {
    Image m{makeIntel(false)};
    m.i16(2, points);
    m.i16(used, points);
    const std::string path = writeTemp(m.b, "used.c3d");
    const MarkerFile f = readC3d(path);
    std::filesystem::remove(path);
    if (points == 1) {
      EXPECT_EQ(f.labels, std::vector<std::string>({"HEEL"}));
      EXPECT_EQ(f.labels_beyond_used, 1u);
      EXPECT_EQ(labelNotes(f), "; 1 labels beyond POINT:USED ignored");
    } else {
      EXPECT_EQ(f.labels, std::vector<std::string>({"HEEL", "TOE", "*3"}));
      EXPECT_EQ(f.labels_made, 1u);
      EXPECT_EQ(labelNotes(f), "; 1 unlabelled points named *k");
    }
    ASSERT_FALSE(f.frames_m.empty());
    EXPECT_EQ(f.frames_m[0].size(), static_cast<size_t>(points));
  }
}

namespace {
// The hand-made image's last record (BYTES: a name of 5, type, 1 dimension of 2, 2 values, an empty description)
// given its own length as next-offset, so that records can be added after it (Image::record from m.pos).
void openAfterLast(Image& m) {
  size_t pos = kParams + 4, off_pos = 0;
  for (;;) {
    off_pos = pos + 2 + static_cast<size_t>(std::abs(static_cast<int8_t>(m.b[pos])));
    const size_t off = static_cast<size_t>(m.b[off_pos] | m.b[off_pos + 1] << 8);
    if (off == 0) break;
    pos = off_pos + off;
  }
  m.i16(off_pos, 8);
  m.pos = off_pos + 8;
}

// The image with `pad` junk bytes after its first record (POINT), its next-offset pointing past them.
Bytes withGapAfterFirstRecord(const Bytes& intel, size_t pad) {
  Bytes b = intel;
  const size_t off_pos = kParams + 4 + 2 + 5, end = off_pos + 3;  // the POINT group: offset word, description length
  b.insert(b.begin() + static_cast<std::ptrdiff_t>(end), pad, 0xA5);
  b.erase(b.begin() + static_cast<std::ptrdiff_t>(kData), b.begin() + static_cast<std::ptrdiff_t>(kData + pad));
  b[off_pos] = static_cast<uint8_t>(3 + pad);
  return b;
}
}  // namespace

TEST(C3dProcessor, TheFramesAreWhatTheFileDeclaresBeyondTheHeadersCount) {
  // The header's 16-bit last frame at 65535; the count in TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD (two words,
  // low first: 70000 = 4464 + 65536) or POINT:LONG_FRAMES (a float). The data holds 21 whole frames (3 and the
  // zeros of the block, 512 bytes of 24-byte frames): those are read, and the shortfall noted.
  for (const bool trial : {true, false}) {
    Image m{makeIntel(false)};
    m.i16(8, 65535);
    openAfterLast(m);
    if (trial) {
      m.record("TRIAL", -3, 0, {}, 0);
      const size_t s = m.record("ACTUAL_START_FIELD", 3, 2, {2}, 4);
      m.i16(s, 1);
      const size_t e = m.record("ACTUAL_END_FIELD", 3, 2, {2}, 4, true);
      m.i16(e, 70000 & 0xFFFF);
      m.i16(e + 2, 70000 >> 16);
    } else {
      m.f32(m.record("LONG_FRAMES", 1, 4, {}, 4, true), 70000.0f);
    }
    c3d::ConversionReport rep;
    c3d::convert(m.b, Processor::kMips, &rep);
    EXPECT_EQ(rep.declared_frames, 70000u);
    EXPECT_EQ(rep.frames_from, trial ? "TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD" : "POINT:LONG_FRAMES");
    EXPECT_EQ(rep.first_frame, 1u);
    const size_t whole = 512 / 2 / (4 * kPoints + kAnalogWords);
    EXPECT_EQ(c3d::framesToRead(rep), whole);
    ASSERT_EQ(rep.notes.size(), 1u);
    EXPECT_NE(rep.notes[0].find("70000 frames declared (" + rep.frames_from + "), the data section holds " +
                                std::to_string(whole) + " whole"),
              std::string::npos)
        << rep.notes[0];
    const std::string path = writeTemp(c3d::convert(m.b, Processor::kMips), "long.c3d");
    EXPECT_EQ(readC3d(path).frames_m.size(), whole);
    std::filesystem::remove(path);
  }
  // The header alone: 3 frames (POINT:FRAMES agrees); the block's padding is not taken for frames.
  c3d::ConversionReport rep;
  c3d::convert(makeIntel(true), Processor::kIntel, &rep);
  EXPECT_EQ(rep.declared_frames, 3u);
  EXPECT_EQ(c3d::framesToRead(rep), 3u);
  EXPECT_TRUE(rep.notes.empty());
}

TEST(C3dProcessor, AFloatPointFramesIsGivenToEzc3dAsAnInteger) {
  // ezc3d 1.7.2 refuses a float POINT:FRAMES ("not an INT"), as writers store counts beyond 32767; forEzc3d makes
  // it an int16 and mocart reads the frames itself.
  Image m{makeIntel(false)};
  const std::string key = "FRAMES";
  const size_t frames_name =
      static_cast<size_t>(std::search(m.b.begin() + kParams, m.b.end(), key.begin(), key.end()) - m.b.begin());
  ASSERT_LT(frames_name, kData);
  m.b[frames_name + 5] = 'X';  // the int16 FRAMES renamed FRAMEX
  openAfterLast(m);
  m.f32(m.record("FRAMES", 1, 4, {}, 4, true), 3.0f);
  const std::string path = writeTemp(m.b, "float-frames.c3d");
  EXPECT_THROW(ezc3d::c3d{path}, std::exception);  // ezc3d itself
  const MarkerFile f = readC3d(path);
  EXPECT_EQ(f.frames_m.size(), 3u);
  const std::string packed = writeTemp(c3d::forEzc3d(m.b), "float-frames-ezc3d.c3d");
  const ezc3d::c3d e(packed);
  // An integer now (ezc3d then sets it to the frames it read: none, the image has no data).
  EXPECT_NO_THROW(e.parameters().group("POINT").parameter("FRAMES").valuesAsInt());
  EXPECT_EQ(e.parameters().group("POINT").parameter("FRAMEX").valuesAsInt().at(0), kFrames);
  std::filesystem::remove(path);
  std::filesystem::remove(packed);
}

TEST(C3dProcessor, RecordsWithGapsBetweenThemArePackedForEzc3d) {
  // A next-offset past the record's own end (spare bytes after it) is the format's; ezc3d 1.7.2 refuses it ("The
  // format is not standard"). forEzc3d gives the records one after another: the same image as without the gap.
  const Bytes intel = makeIntel(true);
  const Bytes gapped = withGapAfterFirstRecord(intel, 5);
  const std::string path = writeTemp(gapped, "gapped.c3d"), plain = writeTemp(intel, "plain.c3d");
  EXPECT_THROW(ezc3d::c3d{path}, std::exception);  // ezc3d itself
  EXPECT_EQ(c3d::forEzc3d(gapped), c3d::forEzc3d(intel));
  EXPECT_EQ(c3d::forEzc3d(intel).size(), 2 * 512u);  // header and parameters, no data
  expectSameReading(readC3d(plain), readC3d(path));
  // Locked records (negative name lengths) and the gap, as MIPS: the same reading.
  Bytes locked = gapped;
  locked[kParams + 4] = static_cast<uint8_t>(-5);
  const std::string lp = writeTemp(c3d::convert(locked, Processor::kMips), "locked.c3d");
  expectSameReading(readC3d(plain), readC3d(lp));
  for (const auto& p : {path, plain, lp}) std::filesystem::remove(p);
}
