// mocart-eval's vibration section (tools/src/eval/vibration_report.hpp, docs/vibration.md) on synthetic world
// markers: a stationary marker with a known AR(1) shake while the cart moves, white noise while it stands, slow
// drift and a walking rhythm on top. The measured s.d. must be the shake's high-passed s.d., computed from the
// AR(1) spectrum and the filter's own response.
#include "mocart/reporting/vibration_report.hpp"
#include "test_tools_util.hpp"
#include "vibration_log.hpp"

#include "mocart/convert.hpp"
#include "mocart/sim/rng.hpp"

#include <mocart/markers_world_t.hpp>
#include <mocart/vibration_t.hpp>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <cmath>
#include <fstream>

using namespace mocart;
using namespace mocart::eval::vibration;

namespace {

constexpr double kRate = 100.0, kPi = 3.14159265358979323846;
constexpr double kCorrS = 0.02;       // the shake's correlation time (sim.mocap.vibration_corr_s)
constexpr double kShakeM = 2.0e-3;    // its s.d. while moving, m (unfiltered)
constexpr double kNoiseM = 0.024e-3;  // white measurement noise, m s.d. (the paper's still figure)

/// The variance fraction that passes zero-phase filtering (|H|^4) of a unit-variance discrete AR(1) with
/// coefficient a (a = 0: white noise): (1/pi) int_0^pi S(w) |H(w)|^4 dw, S(w) = (1 - a^2) / (1 - 2a cos w + a^2).
double passedFraction(double a, const Options& o) {
  const signal::Sos sos = signal::butterworthHighpass(o.order, o.cutoff_hz, kRate);
  const int n = 20000;
  double sum = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double w = kPi * k / n;
    const double s = (1 - a * a) / (1 - 2 * a * std::cos(w) + a * a);
    const double g = signal::zeroPhasePowerGain(sos, w * kRate / (2 * kPi), kRate);
    sum += (k == 0 || k == n ? 0.5 : 1.0) * s * g;
  }
  return sum / n;
}

struct Synthetic {
  std::vector<WorldMarkers> frames;         ///< what the markers' channel carries
  std::vector<Eigen::Vector3d> shake_cart;  ///< per frame: the shake in the cart frame (for VIBRATION)
};

/// 150 s at 100 Hz: still for 30 s, then moving at 1 m/s along x with yaw `yaw`. STILL_01 at (3, 0.5, 1) with drift
/// (5 mm at 0.05 Hz and 0.1 mm/s on x, 2 mm at 0.1 Hz on y), a 1 mm walking rhythm at 1.8 Hz on z while moving, the
/// AR(1) shake (kShakeM, kCorrS) while moving, white noise always; its visibility: one frame missing at 60 s
/// (bridged), 50 at 100 s (split), a 1 s run at 141 s (dropped). A moving marker FOOT_L, never measured, and
/// STILL_02 seen twice (a short run). compensated: the shake left out of the markers (as the live estimator would).
Synthetic synthetic(double yaw, bool compensated, uint64_t seed = 7) {
  sim::Rng rng(seed, 3);
  Synthetic s;
  const double a = std::exp(-1.0 / (kRate * kCorrS));
  Eigen::Vector3d ar = Eigen::Vector3d::Zero();
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int k = 0; k <= 15000; ++k) {
    const double t = k / kRate;
    for (int i = 0; i < 3; ++i) ar(i) = a * ar(i) + std::sqrt(1 - a * a) * rng.normal();
    const bool moving = t >= 30.0;
    WorldMarkers f;
    f.time_us = 1'700'000'000'000'000 + static_cast<int64_t>(std::llround(t * 1e6));
    f.frame_number = k + 1;
    f.cart.x_m = moving ? (t - 30.0) * std::cos(yaw) : 0.0;
    f.cart.y_m = moving ? (t - 30.0) * std::sin(yaw) : 0.0;
    f.cart.yaw_rad = yaw;
    const Eigen::Vector3d shake_cart = moving ? Eigen::Vector3d(kShakeM * ar) : Eigen::Vector3d::Zero();
    s.shake_cart.push_back(shake_cart);
    Eigen::Vector3d p(3.0 + 5e-3 * std::sin(2 * kPi * 0.05 * t) + 1e-4 * t, 0.5 + 2e-3 * std::sin(2 * kPi * 0.1 * t),
                      1.0 + (moving ? 1e-3 * std::sin(2 * kPi * 1.8 * t) : 0.0));
    p += Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * kNoiseM;
    if (!compensated) p += r * shake_cart;
    const bool visible =
        k != 6000 && !(k >= 10000 && k < 10050) && !(k >= 14000 && k < 14100) && !(k >= 14200 && k < 14250);
    Marker m;
    m.label = "STILL_01";
    m.visible = visible;
    if (visible) m.p_m = p;
    f.markers.push_back(m);
    Marker foot;
    foot.label = "FOOT_L";
    foot.visible = true;
    foot.p_m = Eigen::Vector3d(f.cart.x_m + 1.0 + 0.3 * std::sin(2 * kPi * 0.9 * t), 0.1, 0.05);
    f.markers.push_back(foot);
    if (k == 500 || k == 501) {
      Marker other;
      other.label = "STILL_02";
      other.visible = true;
      other.p_m = Eigen::Vector3d(4.0, -0.5, 0.0);
      f.markers.push_back(other);
    }
    s.frames.push_back(std::move(f));
  }
  return s;
}

}  // namespace

TEST(VibrationReport, MeasuresTheHighPassedShakeMovingAndTheNoiseStill) {
  const Options opt;  // 4th-order Butterworth, 5 Hz, zero phase
  const Synthetic s = synthetic(0.0, false);
  const Source src = measure("raw", s.frames, opt);
  const double a = std::exp(-1.0 / (kRate * kCorrS));
  // Moving: the shake's high-passed s.d. plus the noise's (independent): 2 mm * sqrt(0.596) = 1.544 mm per axis.
  const double moving =
      std::sqrt(kShakeM * kShakeM * passedFraction(a, opt) + kNoiseM * kNoiseM * passedFraction(0, opt));
  EXPECT_NEAR(passedFraction(a, opt), 0.772 * 0.772, 0.005);  // the design note's 77 % of the shake's s.d.
  // Still: white noise, (1/pi) int |H|^4 = 0.885 of its variance: 0.024 mm * 0.941 = 0.0226 mm.
  EXPECT_NEAR(passedFraction(0, opt), 0.885, 0.002);
  const double still = kNoiseM * std::sqrt(passedFraction(0, opt));
  ASSERT_GT(src.moving.samples, 10000);
  ASSERT_GT(src.still.samples, 2500);
  for (int i = 0; i < 3; ++i) {
    // ~11000 moving samples of a process correlated over a few samples: the s.d.'s own error ~1 %; 5 % allowed.
    EXPECT_NEAR(src.moving.sd_m[i], moving, 0.05 * moving) << "axis " << i;
    // ~2900 still samples of filtered white noise: ~1.5 %; 6 % allowed. The drift (5 mm) is gone.
    EXPECT_NEAR(src.still.sd_m[i], still, 0.06 * still) << "axis " << i;
  }
  EXPECT_NEAR(src.moving.largest(), moving, 0.05 * moving);
}

TEST(VibrationReport, CountsRunsGapsEdgesAndDroppedRuns) {
  const Options opt;
  const Source src = measure("raw", synthetic(0.0, false).frames, opt);
  // STILL_01: [0, 100 s) with one frame bridged at 60 s, split by the 50-frame gap, [100.5, 140 s), the 1 s run at
  // 141 s dropped, [142.5, 150 s]; STILL_02's two frames dropped too.
  EXPECT_EQ(src.runs, 3);
  EXPECT_EQ(src.runs_short, 2);
  EXPECT_EQ(src.samples_short, 100 + 2);
  EXPECT_EQ(src.samples_bridged, 1);
  EXPECT_EQ(src.gaps_split, 3);               // the 50-frame gap, and either side of the dropped 1 s run
  EXPECT_EQ(src.samples_edge, 3 * 2 * 50);    // 0.5 s at each end of each run
  EXPECT_EQ(src.samples_transition, 2 * 50);  // 0.5 s either side of the start at 30 s
  EXPECT_EQ(src.still.samples + src.moving.samples + src.samples_edge + src.samples_transition,
            9999 + 3950 + 751);  // every visible STILL_01 sample of the three runs is accounted for
}

TEST(VibrationReport, WithoutTheFilterTheDriftWouldDominate) {
  // The measurement is the filter's: at a cut-off far below the drift (order 1, 0.01 Hz) the still figure is the
  // drift's millimetres, not the noise's hundredths.
  Options opt;
  opt.order = 1;
  opt.cutoff_hz = 0.01;
  const Source src = measure("raw", synthetic(0.0, false).frames, opt);
  EXPECT_GT(src.still.largest(), 0.5e-3);
}

TEST(VibrationReport, OnlyLabelsMatchingTheRegexAreStationary) {
  Options opt;
  opt.stationary = "^FOOT_";
  const auto s = synthetic(0.0, false);
  EXPECT_EQ(stationaryLabels(s.frames, opt), std::vector<std::string>{"FOOT_L"});
  opt.stationary = "^STILL_";
  EXPECT_EQ(stationaryLabels(s.frames, opt), (std::vector<std::string>{"STILL_01", "STILL_02"}));
  opt.stationary = "NOPE";
  EXPECT_EQ(measure("raw", s.frames, opt).runs, 0);
  opt.stationary = "([";
  EXPECT_ANY_THROW(stationaryLabels(s.frames, opt));
}

TEST(VibrationReport, AddBackRotatesTheCartFrameOffsetByTheYaw) {
  WorldMarkers f;
  f.frame_number = 5;
  f.cart.yaw_rad = kPi / 2;
  Marker m;
  m.label = "STILL_01";
  m.visible = true;
  m.p_m = Eigen::Vector3d(1.0, 2.0, 3.0);
  f.markers = {m};
  WorldMarkers g = f;
  g.frame_number = 6;
  std::map<int64_t, Offset> off;
  off[5] = {true, Eigen::Vector3d(0.001, 0.0, 0.002)};  // forward 1 mm: at yaw 90 deg that is world +y
  off[6] = {false, Eigen::Vector3d(0.5, 0.5, 0.5)};     // not applied: nothing to add back
  int64_t n = 0;
  const auto out = addBack({f, g}, off, &n);
  EXPECT_EQ(n, 1);
  EXPECT_NEAR(out[0].markers[0].p_m.x(), 1.0, 1e-12);
  EXPECT_NEAR(out[0].markers[0].p_m.y(), 2.001, 1e-12);
  EXPECT_NEAR(out[0].markers[0].p_m.z(), 3.002, 1e-12);
  EXPECT_EQ(out[1].markers[0].p_m, g.markers[0].p_m);
}

TEST(VibrationReport, ALogWithVibrationGetsRawAndCompensatedColumnsAndTheReportRow) {
  // MARKERS_WORLD compensated (shake removed), VIBRATION carrying the removed shake (cart frame, yaw 0.6 rad): the
  // raw column adds it back and measures the shake, the compensated one the noise alone.
  const double yaw = 0.6;
  const Synthetic s = synthetic(yaw, true);
  test::TempDir dir;
  const std::string log = dir.file("vib.lcmlog");
  {
    LogWriter w(log);
    for (size_t i = 0; i < s.frames.size(); ++i) {
      const WorldMarkers& f = s.frames[i];
      w.write(f.time_us, "MARKERS_WORLD", encode(toLcm(f, static_cast<int64_t>(i))));
      vibration_t v{};
      v.utime = f.time_us;
      v.seq = static_cast<int64_t>(i);
      v.frame_number = f.frame_number;
      v.references = 1;
      v.valid = true;
      v.applied = true;
      for (int k = 0; k < 3; ++k) v.offset_m[k] = s.shake_cart[i](k);
      w.write(f.time_us, "VIBRATION", encode(v));
    }
    w.write(s.frames.back().time_us, "VIBRATION", std::vector<uint8_t>{1, 2, 3});  // damaged: counted
    w.close();
  }
  const SessionVibration sv = analyseLog(log, Options{}, dir.file(""));
  ASSERT_EQ(sv.markers, (std::vector<std::string>{"STILL_01", "STILL_02"}));
  EXPECT_NEAR(sv.rate_hz, kRate, 1e-6);
  EXPECT_EQ(sv.vibration_messages, 15001);
  EXPECT_EQ(sv.vibration_applied, 15001);
  EXPECT_EQ(sv.undecodable, 1);
  ASSERT_EQ(sv.sources.size(), 2u);
  EXPECT_EQ(sv.sources[0].name, "raw");
  EXPECT_EQ(sv.sources[1].name, "live compensated");
  const double a = std::exp(-1.0 / (kRate * kCorrS));
  const double moving = kShakeM * std::sqrt(passedFraction(a, Options{}));
  const double noise = kNoiseM * std::sqrt(passedFraction(0, Options{}));
  EXPECT_NEAR(sv.sources[0].moving.largest(), moving, 0.06 * moving);
  EXPECT_NEAR(sv.sources[1].moving.largest(), noise, 0.1 * noise);  // the shake removed: the noise is left
  EXPECT_EQ(sv.sources[0].frames_restored, 15001);
  // The spectrum: the raw column's is above the compensated one's at 10 Hz by about the shake over the noise.
  ASSERT_GT(sv.sources[0].spectrum.segments, 0);
  const auto& f = sv.sources[0].spectrum.f_hz;
  const size_t k10 = static_cast<size_t>(std::lround(10.0 / (f[1] - f[0])));
  EXPECT_GT(sv.sources[0].spectrum.density[k10], 100 * sv.sources[1].spectrum.density[k10]);
  EXPECT_TRUE(std::filesystem::exists(dir.file(sv.spectrum_png)));
  // The report: the paper's row and both columns; the JSON likewise.
  const std::string md = markdown({sv});
  EXPECT_NE(md.find("| paper | | | | **0.024** | | | | **2.27** (up to)"), std::string::npos) << md;
  EXPECT_NE(md.find("| live compensated |"), std::string::npos);
  EXPECT_NE(md.find("order 4, cut-off 5 Hz"), std::string::npos);
  const auto j = json({sv});
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["columns"].size(), 2u);
  EXPECT_NEAR(j[0]["columns"][0]["moving"]["largest_m"].get<double>(), sv.sources[0].moving.largest(), 1e-15);
  EXPECT_EQ(j[0]["undecodable"].get<int>(), 1);
}

TEST(VibrationReport, ALogWithoutStationaryMarkersHasNoSection) {
  test::TempDir dir;
  const std::string log = dir.file("none.lcmlog");
  {
    LogWriter w(log);
    WorldMarkers f;
    f.time_us = 1'700'000'000'000'000;
    Marker m;
    m.label = "FOOT_L";
    m.visible = true;
    m.p_m = Eigen::Vector3d(1, 0, 0);
    f.markers = {m};
    w.write(f.time_us, "MARKERS_WORLD", encode(toLcm(f, 0)));
    w.close();
  }
  const SessionVibration sv = analyseLog(log, Options{}, "");
  EXPECT_TRUE(sv.markers.empty());
  EXPECT_TRUE(sv.sources.empty());
  EXPECT_EQ(markdown({sv}), "");
  EXPECT_TRUE(json({sv}).empty());
}
