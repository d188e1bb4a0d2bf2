// The compact marker channels (bus/include/mocart/compact_markers.hpp): a frame's positions in micrometres come back
// within half a micrometre with their layout's labels and ids; a 100-marker frame fits one datagram of a 1,500-byte
// link; layouts go out first, on a change and once a second; a reader holds frames that came before any layout and
// counts those whose layout never came.
#include "mocart/compact_markers.hpp"
#include "mocart/wire.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace mocart;
using namespace mocart::compact;

namespace {

std::vector<Marker> someMarkers(size_t n, double scale = 1.0) {
  std::vector<Marker> v(n);
  for (size_t i = 0; i < n; ++i) {
    Marker& m = v[i];
    m.label = i == 3 ? "" : "marker_" + std::to_string(i);
    m.id = static_cast<int32_t>(100 + i);
    m.visible = i % 7 != 5;
    const double k = static_cast<double>(i);
    m.p_m = m.visible ? Eigen::Vector3d(scale * (0.1234567 * k - 2.0), -1.5 + 0.0314159 * k, 0.001 * k + 0.0000004)
                      : Eigen::Vector3d::Constant(kNaN);
    m.residual_m = m.visible && i % 3 ? 0.0001 * k : kNaN;
  }
  return v;
}

StampedMocap someFrame(size_t n) {
  StampedMocap s;
  s.sample.time_us = 1'700'000'000'123'456;
  s.sample.seq = 42;
  s.sample.frame_number = 9001;
  s.device_utime = 77;
  s.recv_utime = s.sample.time_us + 310;
  s.sample.markers = someMarkers(n);
  return s;
}

/// The UDP payload LCM sends for a short message: "LC02", a sequence number, the channel with its NUL, the bytes.
size_t datagramBytes(const std::string& channel, size_t payload) { return 8 + channel.size() + 1 + payload; }

}  // namespace

TEST(CompactMarkers, AMocapFrameComesBackWithinHalfAMicrometreWithItsLayoutsLabels) {
  const StampedMocap f = someFrame(50);
  LayoutSender sender;
  int64_t id = 0;
  ASSERT_TRUE(sender.due(f.sample.markers, f.sample.time_us, id));
  std::vector<uint8_t> layout, points;
  sender.encode(f.sample.markers, id, f.sample.time_us, 0, layout);
  encodeMocapPoints(f, id, points);
  EXPECT_EQ(points.size(), 710u);  // 8 + 6 x 8 + 4 + 50 x 13: MOCAP's frame of these markers is 2,297 bytes

  MarkerLayouts layouts;
  ASSERT_TRUE(layouts.addLayout(layout.data(), layout.size()));
  MocapFrame out;
  int64_t dev = 0, recv = 0;
  ASSERT_EQ(layouts.decodeMocap(points.data(), points.size(), out, &dev, &recv), MarkerLayouts::Result::kOk);
  EXPECT_EQ(out.time_us, f.sample.time_us);
  EXPECT_EQ(out.seq, 42);
  EXPECT_EQ(out.frame_number, 9001);
  EXPECT_EQ(dev, 77);
  EXPECT_EQ(recv, f.recv_utime);
  ASSERT_EQ(out.markers.size(), 50u);
  for (size_t i = 0; i < 50; ++i) {
    const Marker &a = f.sample.markers[i], &b = out.markers[i];
    EXPECT_EQ(b.label, a.label);
    EXPECT_EQ(b.id, a.id);
    EXPECT_EQ(b.visible, a.visible) << i;
    if (!a.visible) {
      EXPECT_TRUE(std::isnan(b.p_m.x()) && std::isnan(b.residual_m));
      continue;
    }
    EXPECT_LE((b.p_m - a.p_m).cwiseAbs().maxCoeff(), 0.5e-6 + 1e-12) << i;
    if (std::isnan(a.residual_m)) {
      EXPECT_TRUE(std::isnan(b.residual_m)) << i;
    } else {
      EXPECT_NEAR(b.residual_m, a.residual_m, 25e-6) << i;
    }
  }
}

TEST(CompactMarkers, AHundredMarkerFrameIsOneDatagramOnAFifteenHundredByteLink) {
  // 1,500-byte MTU: 1,472 bytes of UDP payload after the IPv4 and UDP headers.
  constexpr size_t kUdpPayload = 1500 - 20 - 8;
  std::vector<uint8_t> points;
  encodeMocapPoints(someFrame(100), 1, points);
  EXPECT_LE(datagramBytes("MOCAP_POINTS", points.size()), kUdpPayload);
  WorldMarkers w;
  w.markers = someMarkers(100);
  encodeWorldPoints(w, 0, 1, points);
  EXPECT_LE(datagramBytes("MARKERS_WORLD_SMOOTHED_POINTS", points.size()), kUdpPayload);
  // and the largest frame that still fits
  encodeMocapPoints(someFrame(107), 1, points);
  EXPECT_LE(datagramBytes("MOCAP_POINTS", points.size()), kUdpPayload);
}

TEST(CompactMarkers, WorldMarkersKilometresFromTheStartKeepMicrometreSteps) {
  WorldMarkers w;
  w.time_us = 5;
  w.frame_number = 6;
  w.method = Method::kFused;
  w.cart.x_m = 4321.123456789;  // 4 km out: a float32 would step 0.5 mm here
  w.cart.y_m = -2876.987654321;
  w.cart.yaw_rad = 12.3;
  w.markers = someMarkers(20);
  for (Marker& m : w.markers) m.p_m += Eigen::Vector3d(w.cart.x_m, w.cart.y_m, 0.0);
  std::vector<uint8_t> layout, points;
  LayoutSender sender;
  int64_t id = 0;
  sender.due(w.markers, w.time_us, id);
  sender.encode(w.markers, id, w.time_us, 0, layout);
  encodeWorldPoints(w, 17, id, points);
  MarkerLayouts layouts;
  ASSERT_TRUE(layouts.addLayout(layout.data(), layout.size()));
  WorldMarkers out;
  int64_t seq = -1;
  ASSERT_EQ(layouts.decodeWorld(points.data(), points.size(), out, &seq), MarkerLayouts::Result::kOk);
  EXPECT_EQ(seq, 17);
  EXPECT_EQ(out.method, Method::kFused);
  EXPECT_EQ(out.cart.x_m, w.cart.x_m);
  EXPECT_EQ(out.cart.yaw_rad, w.cart.yaw_rad);
  for (size_t i = 0; i < w.markers.size(); ++i) {
    if (!w.markers[i].visible) continue;
    EXPECT_LE((out.markers[i].p_m - w.markers[i].p_m).cwiseAbs().maxCoeff(), 0.5e-6 + 1e-9) << i;
  }
}

TEST(CompactMarkers, APositionBeyondTheRangeIsNotSeenAndCounted) {
  EXPECT_EQ(toMicrometres(2147.0), 2147000000);
  EXPECT_EQ(toMicrometres(-2147.0), -2147000000);
  EXPECT_EQ(toMicrometres(2148.0), kNotSeen);
  EXPECT_EQ(toMicrometres(kNaN), kNotSeen);
  EXPECT_EQ(toResidualCode(0.02), kResidualMax);  // 20 mm: written as 12.7 mm
  EXPECT_EQ(toResidualCode(-1.0), kResidualUnknown);
  StampedMocap f = someFrame(4);
  f.sample.markers[1].p_m.x() = 5000.0;
  int64_t out_of_range = 0;
  std::vector<uint8_t> points;
  encodeMocapPoints(f, layoutId(f.sample.markers), points, &out_of_range);
  EXPECT_EQ(out_of_range, 1);
  MarkerLayouts layouts;
  std::vector<uint8_t> layout;
  LayoutSender().encode(f.sample.markers, layoutId(f.sample.markers), 0, 0, layout);
  ASSERT_TRUE(layouts.addLayout(layout.data(), layout.size()));
  MocapFrame out;
  ASSERT_EQ(layouts.decodeMocap(points.data(), points.size(), out), MarkerLayouts::Result::kOk);
  EXPECT_FALSE(out.markers[1].visible);
  EXPECT_TRUE(out.markers[0].visible);
}

/// What toMicrometres wrote before its rounding was done without std::round: the reference it must equal.
int32_t micrometresByStdRound(double m) {
  const double um = std::round(m / 1e-6);
  if (!std::isfinite(um) || um <= static_cast<double>(kNotSeen) || um > 2147483647.0) return kNotSeen;
  return static_cast<int32_t>(um);
}

TEST(CompactMarkers, RoundingIsStdRoundsHalfAwayFromZeroExactly) {
  std::vector<double> v = {0.0,
                           -0.0,
                           0.5e-6,
                           -0.5e-6,
                           1.5e-6,
                           -2.5e-6,
                           0.49999999999999994e-6,
                           2147.4836475,
                           2147.4836474999,
                           2147.4836485,
                           -2147.4836475,
                           -2147.4836485,
                           -2147.483648,
                           2147.483648,
                           4294.967296,
                           -4294.967296,
                           1e300,
                           -1e300,
                           std::nextafter(0.5e-6, 0.0),
                           kNaN,
                           INFINITY};
  // Every half step of the first and last few thousand micrometres of the range, and a sweep between.
  for (int64_t k = -4000; k <= 4000; ++k) v.push_back((static_cast<double>(k) + 0.5) * 1e-6);
  for (int64_t k = 2147479000; k <= 2147484000; ++k) v.push_back(static_cast<double>(k) * 1e-6 + 0.5e-6);
  for (int64_t k = 2147479000; k <= 2147484000; ++k) v.push_back(-(static_cast<double>(k) * 1e-6 + 0.5e-6));
  for (double x = -3000.0; x <= 3000.0; x += 0.0123456789) v.push_back(x);
  for (const double x : v) EXPECT_EQ(toMicrometres(x), micrometresByStdRound(x)) << x;
  for (int k = 0; k <= 600; ++k) {
    const double r = k * 25e-6;  // every half step of the 50 um code, and past its end
    EXPECT_EQ(toResidualCode(r), static_cast<uint8_t>(std::min(254.0, std::round(r / 50e-6)))) << r;
  }
}

TEST(CompactMarkers, AFrameKeepsItsLayoutIdAndTheWriterTakesIt) {
  StampedMocap f = someFrame(6);
  const int64_t id = layoutId(f.sample.markers);
  std::vector<uint8_t> layout, points;
  LayoutSender().encode(f.sample.markers, id, 0, 0, layout);
  encodeMocapPoints(f, id, points);
  MarkerLayouts layouts;
  ASSERT_TRUE(layouts.addLayout(layout.data(), layout.size()));
  MocapFrame out;
  ASSERT_EQ(layouts.decodeMocap(points.data(), points.size(), out), MarkerLayouts::Result::kOk);
  EXPECT_EQ(out.layout_id, id);
  // Decoded again into the same frame: the labels are the layout's without being copied again.
  ASSERT_EQ(layouts.decodeMocap(points.data(), points.size(), out), MarkerLayouts::Result::kOk);
  for (size_t i = 0; i < out.markers.size(); ++i) EXPECT_EQ(out.markers[i].label, f.sample.markers[i].label);
  // A frame of another layout into the same frame: its own labels.
  StampedMocap g = someFrame(6);
  g.sample.markers[2].label = "OTHER";
  const int64_t gid = layoutId(g.sample.markers);
  LayoutSender().encode(g.sample.markers, gid, 0, 0, layout);
  ASSERT_TRUE(layouts.addLayout(layout.data(), layout.size()));
  encodeMocapPoints(g, gid, points);
  ASSERT_EQ(layouts.decodeMocap(points.data(), points.size(), out), MarkerLayouts::Result::kOk);
  EXPECT_EQ(out.layout_id, gid);
  EXPECT_EQ(out.markers[2].label, "OTHER");
  // The sender takes a known id as it is, and hashes the markers when none is known.
  LayoutSender s;
  int64_t got = 0;
  EXPECT_TRUE(s.due(out.markers, 0, got, gid));
  EXPECT_EQ(got, gid);
  EXPECT_TRUE(s.due(f.sample.markers, 0, got));
  EXPECT_EQ(got, id);
}

TEST(CompactMarkers, TheLayoutGoesFirstOnAChangeAndOnceASecond) {
  LayoutSender s;
  std::vector<Marker> m = someMarkers(5);
  std::vector<uint8_t> buf;
  int64_t id = 0, id2 = 0;
  ASSERT_TRUE(s.due(m, 1'000'000, id));
  s.encode(m, id, 1'000'000, 0, buf);
  EXPECT_FALSE(s.due(m, 1'005'000, id2));
  EXPECT_EQ(id2, id);
  EXPECT_FALSE(s.due(m, 1'999'999, id2));
  EXPECT_TRUE(s.due(m, 2'000'000, id2));  // a second of frame time: again
  EXPECT_TRUE(s.due(m, 999'000, id2));    // time went back (a new session): again
  m[2].label = "renamed";
  EXPECT_TRUE(s.due(m, 1'005'000, id2));
  EXPECT_NE(id2, id);
  s.encode(m, id2, 1'005'000, 0, buf);
  EXPECT_EQ(s.sent(), 2);
  // The same markers give the same id in any process (a restarted driver, the estimator's world layout).
  EXPECT_EQ(layoutId(m), id2);
  EXPECT_EQ(layoutId(someMarkers(5)), id);
  EXPECT_NE(layoutId(someMarkers(4)), id);
}

TEST(CompactMarkers, ALayoutWhoseIdIsNotItsContentsIsRefusedAndCounted) {
  std::vector<Marker> m = someMarkers(3);
  std::vector<uint8_t> layout;
  LayoutSender().encode(m, layoutId(m) + 1, 0, 0, layout);
  MarkerLayouts layouts;
  EXPECT_FALSE(layouts.addLayout(layout.data(), layout.size()));
  EXPECT_FALSE(layouts.addLayout(layout.data(), 7));
  EXPECT_EQ(layouts.badLayouts(), 2);
  EXPECT_EQ(layouts.layouts(), 0);
}

TEST(CompactMarkers, AFrameOfAnotherMarkerCountIsAMismatchNotAnOverread) {
  StampedMocap f = someFrame(6);
  std::vector<uint8_t> layout, points;
  const int64_t id = layoutId(someMarkers(5));
  LayoutSender().encode(someMarkers(5), id, 0, 0, layout);
  encodeMocapPoints(f, id, points);  // six positions under a five-marker layout
  MarkerLayouts layouts;
  ASSERT_TRUE(layouts.addLayout(layout.data(), layout.size()));
  MocapFrame out;
  EXPECT_EQ(layouts.decodeMocap(points.data(), points.size(), out), MarkerLayouts::Result::kCountMismatch);
  EXPECT_EQ(layouts.decodeMocap(points.data(), points.size() - 1, out), MarkerLayouts::Result::kMalformed);
}

TEST(CompactMarkers, TheNewestLayoutsAreKeptAndTheLeastRecentlySeenGoes) {
  MarkerLayouts layouts;
  std::vector<uint8_t> layout;
  std::vector<int64_t> ids;
  for (size_t n = 1; n <= MarkerLayouts::kMaxLayouts + 1; ++n) {
    const auto m = someMarkers(n);
    ids.push_back(layoutId(m));
    LayoutSender().encode(m, ids.back(), 0, 0, layout);
    ASSERT_TRUE(layouts.addLayout(layout.data(), layout.size()));
    if (n == 2) {  // the first seen again: now the second goes first
      LayoutSender().encode(someMarkers(1), ids[0], 0, 0, layout);
      ASSERT_TRUE(layouts.addLayout(layout.data(), layout.size()));
    }
  }
  EXPECT_EQ(layouts.evicted(), 1);
  EXPECT_TRUE(layouts.known(ids[0]));
  EXPECT_FALSE(layouts.known(ids[1]));
  EXPECT_TRUE(layouts.known(ids.back()));
}

TEST(CompactMarkers, FramesBeforeTheFirstLayoutAreHeldAndHandedOutInOrder) {
  PointsStream stream;
  std::vector<int64_t> seen;
  const auto take = [&](const void* d, size_t n) {
    MocapFrame f;
    ASSERT_EQ(stream.layouts().decodeMocap(d, n, f), MarkerLayouts::Result::kOk);
    seen.push_back(f.seq);
  };
  StampedMocap f = someFrame(8);
  const int64_t id = layoutId(f.sample.markers);
  std::vector<uint8_t> points, layout;
  for (int64_t s = 0; s < 3; ++s) {  // a late joiner: three frames before it hears the layout
    f.sample.seq = s;
    encodeMocapPoints(f, id, points);
    stream.points(points.data(), points.size(), take);
  }
  // one of a layout that never comes, held with them
  StampedMocap g = someFrame(9);
  g.sample.seq = 99;
  encodeMocapPoints(g, layoutId(g.sample.markers), points);
  stream.points(points.data(), points.size(), take);
  EXPECT_TRUE(seen.empty());
  EXPECT_EQ(stream.held(), 4u);
  LayoutSender().encode(f.sample.markers, id, 0, 0, layout);
  ASSERT_TRUE(stream.layout(layout.data(), layout.size(), take));
  EXPECT_EQ(seen, (std::vector<int64_t>{0, 1, 2}));
  EXPECT_EQ(stream.held(), 0u);
  EXPECT_EQ(stream.withoutLayout(), 1);
  f.sample.seq = 3;
  encodeMocapPoints(f, id, points);
  stream.points(points.data(), points.size(), take);
  encodeMocapPoints(g, layoutId(g.sample.markers), points);
  stream.points(points.data(), points.size(), take);  // a layout unknown once one is known: counted, not held
  EXPECT_EQ(seen.back(), 3);
  EXPECT_EQ(stream.withoutLayout(), 2);
  EXPECT_EQ(stream.held(), 0u);
}

TEST(CompactMarkers, AFullHoldDropsTheOldestAndCountsIt) {
  PointsStream stream;
  int64_t taken = 0;
  const auto take = [&](const void*, size_t) { ++taken; };
  StampedMocap f = someFrame(2);
  std::vector<uint8_t> points;
  for (size_t i = 0; i < PointsStream::kMaxHeld + 10; ++i) {
    f.sample.seq = static_cast<int64_t>(i);
    encodeMocapPoints(f, layoutId(f.sample.markers), points);
    stream.points(points.data(), points.size(), take);
  }
  EXPECT_EQ(stream.heldDropped(), 10);
  EXPECT_EQ(stream.held(), PointsStream::kMaxHeld);
  EXPECT_EQ(taken, 0);
}

TEST(CompactMarkers, EveryFormOfTheMarkerChannelsIsKnownByItsBase) {
  EXPECT_EQ(markerChannel("MOCAP_LAYOUT").base, "MOCAP");
  EXPECT_EQ(markerChannel("MOCAP_LAYOUT").form, MarkerForm::kLayout);
  EXPECT_EQ(markerChannel("MARKERS_WORLD_SMOOTHED_POINTS").base, "MARKERS_WORLD_SMOOTHED");
  EXPECT_EQ(markerChannel("MARKERS_WORLD_SMOOTHED_POINTS").form, MarkerForm::kPoints);
  EXPECT_EQ(markerChannel("MARKERS_WORLD").form, MarkerForm::kLegacy);
  EXPECT_EQ(markerChannel("MARKERS_WORLD_SMOOTHED").base, "MARKERS_WORLD_SMOOTHED");
  EXPECT_EQ(markerChannel("MOCAP_POINTSX").form, MarkerForm::kNone);
  EXPECT_EQ(markerChannel("GYRO").base, "");
}

// The Python reader (tools/pylib/mocart_markers.py) computes layout_id itself: tests/unit/test_markers.py holds the
// same constant, so the two hashes of these bytes (a UTF-8 label, an empty one, negative and extreme ids) agree.
TEST(CompactMarkers, TheLayoutIdOfAFixedSetIsTheOnePythonComputes) {
  constexpr int64_t kPythonLayoutId = 5549374677054756389;
  std::vector<Marker> m(3);
  m[0].label = "L_HEEL", m[0].id = 7;
  m[1].label = "", m[1].id = -1;
  m[2].label = "STILL_\xc3\xa9", m[2].id = 2147483647;  // "STILL_é"
  EXPECT_EQ(layoutId(m), kPythonLayoutId);
}
