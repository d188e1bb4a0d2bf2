// KVH Format A and DSP-3000: the public test vectors, resynchronisation, and bytes in every possible chunking.
#include "dsp3000.hpp"
#include "gyro_decoders.hpp"
#include "kvh_format_a.hpp"

#include "mocart/convert.hpp"
#include "mocart/drivers/crc.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>

using namespace mocart;
using namespace mocart::drivers;

namespace {
std::vector<uint8_t> hex(const std::string& h) {
  std::vector<uint8_t> b;
  for (size_t i = 0; i + 1 < h.size(); i += 2)
    b.push_back(static_cast<uint8_t>(std::stoi(h.substr(i, 2), nullptr, 16)));
  return b;
}
// The public test frames (REFERENCE.md).
const std::string kFrame1 = "FE81FF55B3D0BBE732193EF430AC19A5BA8F78D63A2905943F7ECBD47768001DADC5F651";
const std::string kFrame2 = "FE81FF553B041F78B9B96613BA234B38BB7C0410B8DEF4803F7F4B7B701F001DF12FB6EE";
const std::string kBadCrc = "FE81FF55B46B86C6B44F5B83B4106D09BB713CB7BBABD9143F7E319A7769001D95BBDB4F";

std::vector<KvhAFrame> parseInChunks(const std::vector<uint8_t>& bytes, std::mt19937& rng, int max_chunk,
                                     KvhFormatAParser& p) {
  std::vector<KvhAFrame> out;
  size_t i = 0;
  std::uniform_int_distribution<int> len(1, max_chunk);
  while (i < bytes.size()) {
    const size_t n = std::min(bytes.size() - i, static_cast<size_t>(len(rng)));
    p.feed(bytes.data() + i, n, out);
    i += n;
  }
  return out;
}
}  // namespace

TEST(Crc, CheckValuesOfTheCatalogue) {
  const std::string s = "123456789";
  const auto* p = reinterpret_cast<const uint8_t*>(s.data());
  EXPECT_EQ(crc32Mpeg2(p, 9), 0x0376E6E7u);
  EXPECT_EQ(crc16CcittFalse(p, 9), 0x29B1);
}

TEST(KvhFormatA, PublicTestFramesDecodeToTheStatedValues) {
  KvhFormatAParser p;
  std::vector<KvhAFrame> out;
  const auto b1 = hex(kFrame1), b2 = hex(kFrame2);
  p.feed(b1.data(), b1.size(), out);
  p.feed(b2.data(), b2.size(), out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].status, 0x77);
  EXPECT_EQ(out[0].seq, 104);
  EXPECT_EQ(out[0].temperature_c, 29);
  EXPECT_TRUE(out[0].gyroValid(2));
  EXPECT_FLOAT_EQ(out[0].accel[2], 0.99529767f);
  EXPECT_EQ(out[1].status, 0x70);  // gyro axes not valid, accelerometers valid
  EXPECT_EQ(out[1].seq, 31);
  EXPECT_FALSE(out[1].gyroValid(0));
  EXPECT_FLOAT_EQ(out[1].gyro[0], 0.0020160358f);
  EXPECT_EQ(p.counters().crc_errors, 0);
}

TEST(KvhFormatA, TheBadCrcFrameIsRejectedAndTheNextGoodFrameIsNotLost) {
  KvhFormatAParser p;
  std::vector<KvhAFrame> out;
  auto b = hex(kBadCrc);
  const auto good = hex(kFrame1);
  b.insert(b.end(), good.begin(), good.end());
  p.feed(b.data(), b.size(), out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].seq, 104);
  EXPECT_EQ(p.counters().crc_errors, 1);
  EXPECT_EQ(p.counters().skipped_bytes, 35);  // slid one byte at a time to the next header
}

TEST(KvhFormatA, SequenceGapsAreCountedAcrossTheWrap) {
  KvhFormatAParser p;
  std::vector<KvhAFrame> out;
  for (int s : {125, 126, 127, 0, 3}) {  // 1 and 2 missing
    KvhAFrame f;
    f.seq = static_cast<uint8_t>(s);
    f.status = 0x77;
    const auto b = encodeKvhA(f);
    p.feed(b.data(), b.size(), out);
  }
  EXPECT_EQ(out.size(), 5u);
  EXPECT_EQ(p.counters().seq_gaps, 2);
}

TEST(KvhFormatA, WholeBytewiseRandomChunksGarbageAndFlippedBits) {
  std::mt19937 rng(42);
  std::vector<uint8_t> stream;
  std::vector<KvhAFrame> sent;
  for (int k = 0; k < 300; ++k) {
    if (k % 7 == 3) {  // garbage between frames, including header look-alikes
      for (int j = 0; j < 11; ++j) stream.push_back(static_cast<uint8_t>(rng()));
      stream.insert(stream.end(), {0xFE, 0x81, 0xFF});
    }
    KvhAFrame f;
    f.gyro = {0.001f * static_cast<float>(k), -0.002f * static_cast<float>(k), 0.5f};
    f.seq = static_cast<uint8_t>(k & 127);
    f.status = 0x77;
    f.temperature_c = static_cast<int16_t>(20 + k % 5);
    const auto b = encodeKvhA(f);
    stream.insert(stream.end(), b.begin(), b.end());
    sent.push_back(f);
  }
  for (int max_chunk : {static_cast<int>(stream.size()), 1, 7, 64}) {
    KvhFormatAParser p;
    const auto got = parseInChunks(stream, rng, max_chunk, p);
    ASSERT_EQ(got.size(), sent.size()) << "chunks up to " << max_chunk;
    for (size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i].gyro[0], sent[i].gyro[0]);
    EXPECT_EQ(p.counters().seq_gaps, 0);
  }
  // Flip bits: every damaged frame is rejected by its CRC (or lost to a damaged header), nothing crashes, and
  // everything that comes out is one of the frames sent.
  auto damaged = stream;
  for (int j = 0; j < 200; ++j) damaged[rng() % damaged.size()] ^= static_cast<uint8_t>(1u << (rng() % 8));
  KvhFormatAParser p;
  const auto got = parseInChunks(damaged, rng, 50, p);
  EXPECT_LT(got.size(), sent.size());
  EXPECT_GT(got.size(), sent.size() / 2);
  EXPECT_GT(p.counters().crc_errors + p.counters().skipped_bytes, 0);
  for (const auto& f : got) EXPECT_NEAR(f.gyro[2], 0.5f, 1e-9);
}

TEST(KvhDecoder, TimestampIsReceiveTimeMinusTheFrameOnTheWire) {
  GyroDeviceConfig c;  // kvh_format_a, 921600 Bd, rate in rad/s, z axis
  KvhADecoder d(c);
  std::vector<Outgoing> out;
  const auto b = hex(kFrame1);
  d.decode(b.data(), b.size(), 1000000000, out);
  ASSERT_EQ(out.size(), 1u);
  const auto m = decode<gyro_t>(out[0].bytes.data(), out[0].bytes.size());
  ASSERT_TRUE(m);
  // 36 bytes x 10 bits / 921600 Bd = 390.6 us
  EXPECT_EQ(m->utime, 1000000000 - 391);
  EXPECT_EQ(m->recv_utime, 1000000000);
  EXPECT_FLOAT_EQ(static_cast<float>(m->yaw_rate_radps), 1.2521936e-09f);
  EXPECT_TRUE(m->valid);
  EXPECT_DOUBLE_EQ(m->dt_s, 0.001);
}

TEST(KvhDecoder, AxisSignAndDeltaAngleOutput) {
  GyroDeviceConfig c;
  c.axis = "x";
  c.sign = -1;
  c.output = "delta_angle";
  c.units = "deg";
  KvhADecoder d(c);
  KvhAFrame f;
  f.gyro = {0.01f, 0, 0};
  f.status = 0x77;
  const auto b = encodeKvhA(f);
  std::vector<Outgoing> out;
  d.decode(b.data(), b.size(), 0, out);
  const auto m = decode<gyro_t>(out[0].bytes.data(), out[0].bytes.size());
  EXPECT_NEAR(m->delta_angle_rad, -0.01 * 3.14159265358979 / 180, 1e-9);
  EXPECT_NEAR(m->yaw_rate_radps, -0.01 * 3.14159265358979 / 180 * 1000, 1e-6);
}

TEST(Dsp3000, TheReferenceStrings) {
  Dsp3000Parser p;
  std::vector<Dsp3000Line> out;
  const std::string partial = "733   1\r\n";  // the tail of a line the driver came in on: skipped
  const std::string line = "       0.015733   1\r\n";
  p.feed(reinterpret_cast<const uint8_t*>(partial.data()), partial.size(), out);
  EXPECT_TRUE(out.empty());
  // No CR/LF yet: keep buffering.
  p.feed(reinterpret_cast<const uint8_t*>(line.data()), line.size() - 2, out);
  EXPECT_TRUE(out.empty());
  p.feed(reinterpret_cast<const uint8_t*>(line.data()) + line.size() - 2, 2, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_DOUBLE_EQ(out[0].value, 0.015733);
  EXPECT_TRUE(out[0].valid);
  EXPECT_EQ(p.counters().skipped_bytes, static_cast<int64_t>(partial.size()));
}

TEST(Dsp3000, InvalidStatusBadLinesAndGarbage) {
  Dsp3000Parser p;
  std::vector<Dsp3000Line> out;
  const std::string s =
      "\n      -1.250000   0\r\nxx garbage\r\n   3.5   1\r\n" + std::string(200, 'z') + "\n  2.0   1\r\n";
  p.feed(reinterpret_cast<const uint8_t*>(s.data()), s.size(), out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_FALSE(out[0].valid);
  EXPECT_DOUBLE_EQ(out[0].value, -1.25);
  EXPECT_DOUBLE_EQ(out[1].value, 3.5);
  EXPECT_DOUBLE_EQ(out[2].value, 2.0);
  EXPECT_EQ(p.counters().bad_lines, 1);
}

TEST(Dsp3000, ChunkingDoesNotChangeTheResultAndFlippedBitsDoNotCrash) {
  std::string s = "junk\n";
  for (int i = 0; i < 500; ++i) s += "      " + std::to_string(0.001 * i) + "   1\r\n";
  std::mt19937 rng(7);
  for (int max_chunk : {1, 3, 40, static_cast<int>(s.size())}) {
    Dsp3000Parser p;
    std::vector<Dsp3000Line> out;
    std::uniform_int_distribution<int> len(1, max_chunk);
    for (size_t i = 0; i < s.size();) {
      const size_t n = std::min(s.size() - i, static_cast<size_t>(len(rng)));
      p.feed(reinterpret_cast<const uint8_t*>(s.data()) + i, n, out);
      i += n;
    }
    ASSERT_EQ(out.size(), 500u);
    EXPECT_NEAR(out[499].value, 0.499, 1e-12);
  }
  std::string d = s;
  for (int j = 0; j < 300; ++j) d[rng() % d.size()] ^= static_cast<char>(1 << (rng() % 8));
  Dsp3000Parser p;
  std::vector<Dsp3000Line> out;
  p.feed(reinterpret_cast<const uint8_t*>(d.data()), d.size(), out);
  EXPECT_GT(out.size(), 100u);
  EXPECT_GT(p.counters().bad_lines, 0);
}

TEST(Dsp3000Decoder, IntegratedModeDifferencesReadings) {
  GyroDeviceConfig c;
  c.protocol = "dsp3000";
  c.dsp3000_mode = "integrated";
  Dsp3000Decoder d(c);
  std::vector<Outgoing> out;
  const std::string s = "\n  10.0   1\r\n  10.5   1\r\n  11.5   1\r\n";
  d.decode(reinterpret_cast<const uint8_t*>(s.data()), s.size(), 5000000, out);
  ASSERT_EQ(out.size(), 2u);  // the first reading only sets the reference
  const auto m = decode<gyro_t>(out[1].bytes.data(), out[1].bytes.size());
  EXPECT_NEAR(m->delta_angle_rad, 1.0 * 3.14159265358979 / 180, 1e-12);
  EXPECT_NEAR(m->yaw_rate_radps, 1.0 * 3.14159265358979 / 180 * 100, 1e-9);
}
