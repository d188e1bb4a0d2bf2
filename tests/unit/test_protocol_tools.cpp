// The protocol tools' logic: the fake serial devices, the fake QTM session, re-parsing raw captures, the protocol
// statistics (tools/src/protocol).
#include "dsp3000.hpp"
#include "fake_qtm_server.hpp"
#include "fake_serial_device.hpp"
#include "gyro_decoders.hpp"
#include "kvh_format_a.hpp"
#include "mcu_protocol.hpp"
#include "protocol_stats.hpp"
#include "reparse.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"

#include <gtest/gtest.h>
#include <mocart/raw_bytes_t.hpp>

#include <cmath>
#include <filesystem>

using namespace mocart;
using namespace mocart::drivers;
using namespace mocart::tools;

namespace {
std::vector<uint8_t> stream(FakeSerialDevice& dev, int frames) {
  std::vector<uint8_t> b;
  for (int k = 0; k < frames; ++k) {
    const auto f = dev.next();
    b.insert(b.end(), f.begin(), f.end());
  }
  return b;
}
}  // namespace

TEST(FakeSerial, KvhFramesCarryTheSequenceAndTheConfiguredFaults) {
  FakeSerialOptions o;
  o.yaw_rate = 0.25;
  o.bad_crc_every = 4;
  o.garbage_every = 5;
  FakeSerialDevice dev(o);
  KvhFormatAParser p;
  std::vector<KvhAFrame> frames;
  const std::vector<uint8_t> all = stream(dev, 200);
  p.feed(all.data(), all.size(), frames);
  EXPECT_EQ(dev.frames(), 200);
  EXPECT_EQ(dev.badCrcSent(), 50);
  EXPECT_EQ(dev.garbageSent(), 40);
  EXPECT_EQ(p.counters().frames, 150);
  EXPECT_GE(p.counters().crc_errors, 50);
  EXPECT_EQ(p.counters().seq_gaps, 50 - 1);  // every 4th frame lost (and 200 % 4 == 0: the last is not a gap)
  ASSERT_FALSE(frames.empty());
  EXPECT_EQ(frames[0].seq, 0);
  EXPECT_FLOAT_EQ(frames[0].gyro[2], 0.25f);
  EXPECT_EQ(frames[0].status, 0x77);
  // The same seed, the same bytes.
  FakeSerialDevice again(o);
  EXPECT_EQ(stream(again, 200), all);
}

TEST(FakeSerial, Dsp3000FollowsTheModeCommands) {
  FakeSerialOptions o;
  o.protocol = "dsp3000";
  o.rate = 100;
  o.yaw_rate = 0.2;
  FakeSerialDevice dev(o);
  Dsp3000Parser p;
  std::vector<Dsp3000Line> lines;
  auto feed = [&](int n) {
    const auto b = stream(dev, n);
    p.feed(b.data(), b.size(), lines);
  };
  feed(3);  // the first (partial) line is skipped by the parser
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_NEAR(lines[1].value, 0.2 * 180 / M_PI, 1e-5);
  const uint8_t a = 'A';
  dev.command(&a, 1);
  EXPECT_EQ(dev.mode(), 'A');
  feed(1);
  EXPECT_NEAR(lines.back().value, 0.2 * 180 / M_PI / 100, 1e-6);
  const uint8_t pz[] = {'P', 'Z'};
  dev.command(pz, 2);
  feed(2);
  EXPECT_NEAR(lines.back().value, 2 * 0.2 * 180 / M_PI / 100, 1e-6);  // integrated from the zero
}

TEST(FakeSerial, McuCountsAtTheConfiguredSpeed) {
  FakeSerialOptions o;
  o.protocol = "mcu";
  o.rate = 100;
  o.speed_mps = 1.2;
  FakeSerialDevice dev(o);
  McuParser p;
  std::vector<McuCounts> c;
  const auto b = stream(dev, 101);
  p.feed(b.data(), b.size(), c);
  ASSERT_EQ(c.size(), 101u);
  EXPECT_EQ(c[100].seq, 100u);
  EXPECT_EQ(c[100].device_time_us, 1000000u);
  EXPECT_EQ(c[100].left, c[100].right);
  EXPECT_NEAR(c[100].left, 1.2 * 4096 / (M_PI * 0.2032), 0.5);  // 1 s at 1.2 m/s
}

namespace {
std::vector<QtmPacket> packets(const std::vector<uint8_t>& b) {
  QtmPacketReader r;
  std::vector<QtmPacket> out;
  r.feed(b.data(), b.size(), out);
  EXPECT_FALSE(r.error());
  return out;
}
}  // namespace

TEST(FakeQtm, HandshakeThenFramesThenNoMoreData) {
  QtmStream src;
  src.labels = {"A", "B"};
  src.rate_hz = 50;
  src.frames = {{{1, 2, 3, 0.5f, 1}, {NAN, NAN, NAN, -1, 2}},
                {{4, 5, 6, 0.5f, 1}, {7, 8, 9, 0.25f, 2}},
                {{0, 0, 0, 0, 1}, {0, 0, 0, 0, 2}}};
  FakeQtmSession s(src, true, 2);
  auto g = packets(FakeQtmSession::greeting());
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].text(), "QTM RT Interface connected");
  std::vector<uint8_t> reply;
  const auto cmds = [&] {
    std::vector<uint8_t> b;
    for (const char* c : {"Version 1.25", "GetParameters 3D", "Bogus", "StreamFrames AllFrames 3DRes"}) {
      const auto p = encodeQtmString(QtmPacketType::kCommand, c);
      b.insert(b.end(), p.begin(), p.end());
    }
    return b;
  }();
  ASSERT_TRUE(s.onBytes(cmds.data(), cmds.size(), reply));
  const auto r = packets(reply);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].text(), "Version set to 1.25");
  EXPECT_EQ(parseQtm3dLabels(r[1].text()), src.labels);
  EXPECT_EQ(r[2].type, static_cast<uint32_t>(QtmPacketType::kError));
  EXPECT_TRUE(s.streaming());
  for (uint32_t k = 1; k <= 2; ++k) {
    const auto d = packets(s.nextFrame());
    ASSERT_EQ(d.size(), 1u);
    QtmFrame f;
    ASSERT_TRUE(parseQtmData(d[0].payload, f));
    EXPECT_EQ(f.frame_number, k);
    EXPECT_EQ(f.timestamp_us, (k - 1) * 20000u);
    EXPECT_EQ(f.component, QtmComponent::k3dRes);
    EXPECT_EQ(f.skipped_components, 1);  // the extra component
    ASSERT_EQ(f.markers.size(), 2u);
    EXPECT_EQ(f.markers[0].x_mm, k == 1 ? 1.f : 4.f);
  }
  const auto end = packets(s.nextFrame());  // --frames 2 reached
  ASSERT_EQ(end.size(), 1u);
  EXPECT_EQ(end[0].type, static_cast<uint32_t>(QtmPacketType::kNoMoreData));
  EXPECT_FALSE(s.streaming());
  EXPECT_EQ(s.sent(), 2);
}

TEST(FakeQtm, StreamOfAMarkerFileIsInMillimetres) {
  MarkerFile f;
  f.rate_hz = 100;
  f.labels = {"L"};
  f.times_s = {0};
  f.frames_m = {{Eigen::Vector3d(0.1, 0.2, 0.3)}};
  f.residuals_m = {{kNaN}};
  const QtmStream s = qtmStreamFromFile(f);
  ASSERT_EQ(s.frames.size(), 1u);
  EXPECT_FLOAT_EQ(s.frames[0][0].x_mm, 100.f);
  EXPECT_FLOAT_EQ(s.frames[0][0].z_mm, 300.f);
  EXPECT_EQ(s.frames[0][0].residual_mm, -1.f);
  EXPECT_EQ(s.frames[0][0].id, 1u);
}

TEST(Reparse, RawCapturesGiveTheDecodersMessages) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("mocart_reparse_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  SessionConfig cfg;
  FakeSerialDevice dev(FakeSerialOptions{});
  std::vector<Outgoing> direct;
  {
    auto dec = makeGyroDecoder(cfg.drivers.gyro);
    LogWriter w((dir / "raw.lcmlog").string());
    for (int k = 0; k < 20; ++k) {
      raw_bytes_t raw;
      const auto b = dev.next();
      raw.utime = 1700000000000000 + 1000 * k;
      raw.num_bytes = static_cast<int32_t>(k == 10 ? 0 : b.size());  // an empty one: a reconnection
      if (k != 10) raw.data = b;
      w.write(raw.utime, channels::kRawGyro, encode(raw));
      if (k == 10) {
        dec->streamRestarted();
      } else {
        dec->decode(b.data(), b.size(), raw.utime, direct);
      }
    }
    w.write(0, channels::kRawGyro, std::vector<uint8_t>{1, 2, 3});  // not a raw_bytes_t
  }
  LogReader r((dir / "raw.lcmlog").string());
  ReparseCounts n;
  {
    LogWriter w((dir / "out.lcmlog").string());
    n = reparse(cfg, r, w);
  }
  EXPECT_EQ(n.raws, 20);
  EXPECT_EQ(n.bad, 1);
  EXPECT_EQ(n.written, static_cast<int64_t>(direct.size()));
  LogReader out((dir / "out.lcmlog").string());
  LogEvent ev;
  size_t i = 0;
  while (out.next(ev)) {
    ASSERT_LT(i, direct.size());
    EXPECT_EQ(ev.channel, direct[i].channel);
    EXPECT_EQ(ev.data, direct[i].bytes);
    ++i;
  }
  EXPECT_EQ(i, direct.size());
  fs::remove_all(dir);
}

TEST(ProtocolStats, EveryStatisticHasEverySession) {
  ProtocolStatsOptions o;
  o.straight = 2;
  o.loops = 1;
  const ProtocolStats s = protocolStats(SessionConfig{}, o);
  ASSERT_EQ(s.size(), 7u);
  for (size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s[i].second.size(), 2u) << s[i].first;  // 2 straight walks; 1 loop each way
    for (double v : s[i].second) EXPECT_TRUE(std::isfinite(v)) << s[i].first;
  }
  const std::string text = formatProtocolStats(s);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 7);
  EXPECT_NE(text.find("gyro return error % (paper 0.3, s.d. 0.16)"), std::string::npos);
}
