// QTM RT packets and components, and real marker files (C3D, TRC) through the foot-referenced method.
#include "mocap_decoders.hpp"
#include "mocap_messages.hpp"
#include "mocart/io/marker_files.hpp"
#include "qtm_protocol.hpp"

#include "mocart/convert.hpp"
#include "mocart/core/foot_reference.hpp"
#include "test_paths.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

using namespace mocart;
using namespace mocart::drivers;

namespace {
QtmFrame frame(uint32_t n, QtmComponent c) {
  QtmFrame f;
  f.frame_number = n;
  f.timestamp_us = 1000000ULL + 10000ULL * n;
  f.component = c;
  for (int i = 0; i < 3; ++i) {
    QtmMarker m;
    m.x_mm = 100.0f * static_cast<float>(i + 1);
    m.y_mm = -5.0f;
    m.z_mm = i == 1 ? std::nanf("") : 30.0f;
    m.residual_mm = 0.4f;
    m.id = static_cast<uint32_t>(7 + i);
    f.markers.push_back(m);
  }
  return f;
}
std::vector<uint8_t> session(int frames, bool extra) {
  auto s = encodeQtmString(QtmPacketType::kCommand, "QTM RT Interface connected");
  const auto x = encodeQtmString(QtmPacketType::kXml, qtm3dParametersXml({"L_HEEL", "L_TOE", "R_HEEL"}, 100));
  s.insert(s.end(), x.begin(), x.end());
  for (int k = 1; k <= frames; ++k) {
    const auto d = encodeQtmData(frame(static_cast<uint32_t>(k), QtmComponent::k3d), extra);
    s.insert(s.end(), d.begin(), d.end());
  }
  return s;
}
// The lowest height, in the cart frame, that any marker whose label passes isFoot reaches in the file.
template <class Pred>
double footFloor(const MarkerFile& f, const MocapTransform& tf, Pred isFoot) {
  double floor = 1e9;
  for (const auto& fr : f.frames_m) {
    for (size_t i = 0; i < f.labels.size(); ++i) {
      if (isFoot(f.labels[i]) && fr[i].allFinite()) floor = std::min(floor, tf.apply(fr[i]).z());
    }
  }
  return floor;
}

// Every frame of a marker file, transformed into the cart frame, through the foot-referenced method.
void runFootMethod(const MarkerFile& f, const MocapTransform& tf, FootReferenced& est) {
  for (size_t k = 0; k < f.frames_m.size(); ++k) {
    MocapFrame m;
    m.time_us = static_cast<int64_t>(std::llround(f.times_s[k] * 1e6));
    for (size_t i = 0; i < f.labels.size(); ++i) {
      Marker mk;
      mk.label = f.labels[i];
      mk.visible = f.frames_m[k][i].allFinite();
      mk.p_m = mk.visible ? tf.apply(f.frames_m[k][i]) : f.frames_m[k][i];
      m.markers.push_back(mk);
    }
    est.update(m);
  }
}
}  // namespace

TEST(QtmProtocol, DataPacketLayoutAndComponents) {
  for (QtmComponent c : {QtmComponent::k3d, QtmComponent::k3dRes, QtmComponent::k3dNoLabels}) {
    const auto b = encodeQtmData(frame(5, c), true);
    // header 8 + data header 16 + unknown component 20 + 3D component 16 + 3 markers x (12 or 16)
    const size_t stride = c == QtmComponent::k3d ? 12 : 16;
    EXPECT_EQ(b.size(), 8 + 16 + 20 + 16 + 3 * stride);
    QtmPacketReader r;
    std::vector<QtmPacket> ps;
    r.feed(b.data(), b.size(), ps);
    ASSERT_EQ(ps.size(), 1u);
    QtmFrame f;
    ASSERT_TRUE(parseQtmData(ps[0].payload, f));
    EXPECT_EQ(f.frame_number, 5u);
    EXPECT_EQ(f.skipped_components, 1);  // the unknown one, skipped by its size
    ASSERT_EQ(f.markers.size(), 3u);
    EXPECT_FLOAT_EQ(f.markers[2].x_mm, 300.0f);
    EXPECT_TRUE(std::isnan(f.markers[1].z_mm));
    if (c == QtmComponent::k3dRes) {
      EXPECT_FLOAT_EQ(f.markers[0].residual_mm, 0.4f);
    }
    if (c == QtmComponent::k3dNoLabels) {
      EXPECT_EQ(f.markers[2].id, 9u);
    }
  }
}

TEST(QtmProtocol, LabelsFromTheParametersXml) {
  EXPECT_EQ(parseQtm3dLabels(qtm3dParametersXml({"A", "B_2", "c"}, 200)), (std::vector<std::string>{"A", "B_2", "c"}));
  EXPECT_TRUE(parseQtm3dLabels("<QTM_Parameters_Ver_1.25><General/></QTM_Parameters_Ver_1.25>").empty());
}

TEST(QtmDecoder, ASessionInAnyChunkingGivesTheSameFramesInMetresAndCartFrame) {
  const auto s = session(50, true);
  MocapDeviceConfig cfg;
  cfg.rotation_rpy_deg = {0, 0, 180};  // the mocap system looks backward
  cfg.translation_m = {1.0, 0, 0};
  for (size_t chunk : {size_t{1}, size_t{13}, s.size()}) {
    QtmDecoder d(cfg);
    std::vector<Outgoing> out;
    for (size_t i = 0; i < s.size(); i += chunk) d.decode(s.data() + i, std::min(chunk, s.size() - i), 5000000, out);
    const auto frames = test::mocapFrames(out);
    ASSERT_EQ(frames.size(), 50u);
    const StampedMocap& m = frames[49];
    EXPECT_EQ(m.sample.frame_number, 50);
    EXPECT_EQ(m.sample.markers[0].label, "L_HEEL");
    // rotated 180 deg about z, then shifted 1 m (on the wire in micrometres: within half of one)
    EXPECT_NEAR(m.sample.markers[0].p_m.x(), 1.0 - 0.1, 0.5e-6 + 1e-12);
    EXPECT_NEAR(m.sample.markers[0].p_m.y(), 0.005, 0.5e-6 + 1e-12);
    EXPECT_FALSE(m.sample.markers[1].visible);
    EXPECT_EQ(m.device_utime, 1500000);
    EXPECT_EQ(d.errors(), 0);
  }
}

TEST(QtmDecoder, FrameGapsAndGarbageAreCounted) {
  MocapDeviceConfig cfg;
  QtmDecoder d(cfg);
  std::vector<Outgoing> out;
  for (uint32_t n : {1u, 2u, 6u}) {
    const auto b = encodeQtmData(frame(n, QtmComponent::k3d), false);
    d.decode(b.data(), b.size(), 0, out);
  }
  EXPECT_EQ(d.seqGaps(), 3);
  // A packet whose components claim more bytes than it has is malformed: counted, not parsed.
  auto bad = encodeQtmData(frame(7, QtmComponent::k3d), false);
  bad[8 + 16] = 0xFF;  // component size
  d.decode(bad.data(), bad.size(), 0, out);
  EXPECT_EQ(test::mocapFrames(out).size(), 3u);
  EXPECT_EQ(d.errors(), 1);
  // Flipped bits anywhere (200 in a session of 100 frames, std::mt19937 seed 1: the same bits everywhere): every
  // damaged packet is counted, every frame that still parses is published, and TCP's lack of resynchronisation
  // shows as a reader error at the first damaged packet size.
  std::mt19937 rng(1);
  auto s = session(100, true);
  for (int j = 0; j < 200; ++j) s[rng() % s.size()] ^= static_cast<uint8_t>(1u << (rng() % 8));
  QtmDecoder d2(cfg);
  out.clear();
  d2.decode(s.data(), s.size(), 0, out);
  const Counters counters = d2.counters();
  std::map<std::string, int64_t> c(counters.begin(), counters.end());
  // What these flips hit: the XML (now 2 labels for 3 markers: counted once), the first frame survives (its extra
  // component skipped), then a packet size stays plausible but wrong: the reader waits for bytes that never come
  // (TCP cannot resynchronise; the client reconnects when the server closes), so nothing more is published and
  // nothing is malformed.
  EXPECT_EQ(c["labels"], 2);
  EXPECT_EQ(c["label_count_mismatch"], 1);
  EXPECT_EQ(c["frames"], 1);
  EXPECT_EQ(c["skipped_components"], 1);
  EXPECT_EQ(c["malformed_packets"], 0);
  EXPECT_EQ(c["frame_gaps"], 0);
  EXPECT_EQ(static_cast<int64_t>(test::mocapFrames(out).size()), c["frames"]);
  EXPECT_EQ(d2.errors(), 0);
}

TEST(MarkerFiles, QualisysC3dReadsAndAnOvergroundWalkGivesNoCartMotion) {
  const MarkerFile f = readC3d(MOCART_TEST_DATA "/c3d/Qualisys.c3d");
  EXPECT_EQ(f.frames_m.size(), 340u);
  EXPECT_EQ(f.labels.size(), 55u);
  EXPECT_NEAR(f.rate_hz, 200.0, 1e-9);
  EXPECT_EQ(f.units, "mm");
  // Seen from a cart that stands still, the stance foot does not move: the foot-referenced estimate of the
  // cart's motion stays near zero while the subject walks ~2.5 m.
  FootConfig fc;
  fc.left_markers = {"L_FCC", "L_FM1", "L_FM5"};
  fc.right_markers = {"R_FCC", "R_FM1", "R_FM5"};
  const MocapTransform identity(MocapDeviceConfig{});
  fc.stance_max_height_m =
      footFloor(f, identity, [](const std::string& l) { return l.find("_F") != std::string::npos; }) + 0.04;
  FootReferenced est(fc);
  runFootMethod(f, identity, est);
  // Measured here: 0.0651 m (backward) of apparent cart motion for raw Eq. 1-2 (foot roll-over and heel-strike
  // sliding of real feet, ~3 % of the distance walked); a method that followed the swing foot would report metres.
  // Unchanged (raw is the paper's baseline); the filter, which measures only planted feet, stays within
  // 2 cm (test_tools_real_foot.cpp), and here within the raw method's error. The file, the foot markers
  // and the method are fixed: the value is deterministic up to floating point, so the tolerance is 1 mm (a change of
  // the method that moves it more must update this number and say why).
  EXPECT_NEAR(est.rawPose().distance_m, -0.0651, 0.001);
  EXPECT_LT(std::abs(est.filteredPose().distance_m), std::abs(est.rawPose().distance_m));
}

TEST(MarkerFiles, TreadmillTrcGivesTheBeltSpeed) {
  const std::string dir = test::sharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "no shared data folder ($MOCART_SHARED_DATA or ../shared/data): reference-only data";
  const std::string path = dir + "/trc/subject01_walk1_treadmill_walk.trc";
  ASSERT_TRUE(std::filesystem::exists(path)) << "the shared data folder " << dir << " has no " << path;
  const MarkerFile f = readTrc(path);
  ASSERT_EQ(f.frames_m.size(), 151u);
  ASSERT_EQ(f.labels.size(), 41u);
  EXPECT_NEAR(f.rate_hz, 60.0, 1e-9);
  // OpenSim is Y up: roll +90 deg turns it into the cart frame's Z up.
  MocapDeviceConfig tc;
  tc.rotation_rpy_deg = {90, 0, 0};
  const MocapTransform tf(tc);
  FootConfig fc;
  fc.left_markers = {"L.Heel", "L.Midfoot.Sup", "L.Toe.Tip"};
  fc.right_markers = {"R.Heel", "R.Midfoot.Sup", "R.Toe.Tip"};
  fc.stance_max_height_m = footFloor(f, tf,
                                     [](const std::string& l) {
                                       return l.find("Heel") != std::string::npos || l.find("Toe") != std::string::npos;
                                     }) +
                           0.05;
  FootReferenced est(fc);
  runFootMethod(f, tf, est);
  // The stance foot rides the belt backward: the "cart" moves forward at the belt speed, ~1.12 m/s
  // (interquartile 1.07-1.14 measured from the stance foot). Eq. 1-2 measured here: 0.96 m/s, 14 % low: real feet
  // roll and the stance switches are not instantaneous. Raw Eq. 1-2 is the paper's baseline and stays as it was
  // (the filter changed, not it: the number is the same). The filter now measures only planted feet and
  // starts without a standstill: its belt speed, within 2 %, is asserted in test_tools_real_foot.cpp.
  const double speed = est.rawPose().distance_m / f.times_s.back();
  EXPECT_NEAR(speed, 0.960, 0.005);  // the measured value (deterministic; 5 mm/s for floating point and platforms)
  EXPECT_NEAR(speed, 1.12, 0.20);    // and within 0.2 m/s of the belt
}

// A QTM frame beyond the wire types' 4096 markers would be published and then rejected by every subscriber's wire
// check: the decoder counts and skips it instead; 4096 markers still go through.
TEST(QtmDecoder, AFrameBeyondTheMarkerLimitIsCountedAndSkipped) {
  QtmDecoder d{MocapDeviceConfig{}};
  QtmFrame f;
  f.timestamp_us = 1000;
  f.frame_number = 1;
  f.has_markers = true;
  f.component = QtmComponent::k3d;
  f.markers.assign(4097, QtmMarker{100.f, 200.f, 30.f, -1.f, 0});
  auto b = encodeQtmData(f, false);
  std::vector<Outgoing> out;
  d.decode(b.data(), b.size(), 5000, out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(d.errors(), 1);
  int64_t too_many = -1;
  for (const auto& [k, v] : d.counters()) {
    if (k == "too_many_markers") too_many = v;
  }
  EXPECT_EQ(too_many, 1);
  f.markers.resize(4096);
  f.frame_number = 2;
  b = encodeQtmData(f, false);
  d.decode(b.data(), b.size(), 6000, out);
  const auto frames = test::mocapFrames(out);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].sample.markers.size(), 4096u);
}

TEST(MarkerFiles, ATrcWithMoreMarkersThanAFrameHoldsIsRefused) {
  const std::string p = (std::filesystem::temp_directory_path() / "mocart_many_markers.trc").string();
  {
    std::ofstream o(p);
    o << "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tUnits\n100\tmm\nFrame#\tTime";
    for (int i = 0; i < 4097; ++i) o << "\tM" << i << "\t\t";
    o << "\n\n1\t0\t1\t2\t3\n";
  }
  try {
    readTrc(p);
    FAIL() << "accepted";
  } catch (const MarkerFileError& e) {
    EXPECT_EQ(std::string(e.what()), p + ": line 4: 4097 markers; a MOCAP frame holds at most 4096");
  }
  std::filesystem::remove(p);
}

// Found by fuzzing: a QTM timestamp near 2^63 us overflowed the clock mapping. The hardened map rejects it (counted
// in clock_rejected) and the frame is kept, stamped with its receive time; the next frame is mapped as before.
TEST(QtmDecoder, AnImplausibleTimestampIsRejectedByTheMapAndItsFrameKept) {
  QtmDecoder d{MocapDeviceConfig{}};
  QtmFrame f = frame(1, QtmComponent::k3d);
  f.has_markers = true;
  f.timestamp_us = 1000000;
  auto b = encodeQtmData(f, false);
  std::vector<Outgoing> out;
  d.decode(b.data(), b.size(), 1700000000000000, out);
  f.timestamp_us = 9153014442815847573ull;
  f.frame_number = 2;
  b = encodeQtmData(f, false);
  d.decode(b.data(), b.size(), 1700000000010000, out);
  f.timestamp_us = 1020000;
  f.frame_number = 3;
  b = encodeQtmData(f, false);
  d.decode(b.data(), b.size(), 1700000000020000, out);
  const auto frames = test::mocapPoints(out);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[1].utime, 1700000000010000);  // the wild one: its receive time
  EXPECT_EQ(frames[2].utime, 1700000000020000);  // 20 ms after the first on the device clock
  int64_t rejected = -1;
  for (const auto& [k, v] : d.counters())
    if (k == "clock_rejected") rejected = v;
  EXPECT_EQ(rejected, 1);
}
