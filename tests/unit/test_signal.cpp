// analysis/signal.hpp: the Butterworth high-pass, zero-phase filtering and Welch's spectrum (docs/vibration.md).
// Reference values from scipy 1.17 (scipy.signal.butter(..., 'highpass', fs=100, output='sos'), sosfreqz,
// sosfiltfilt) where named; the rest are the filters' defining properties.
#include "mocart/analysis/signal.hpp"
#include "mocart/sim/rng.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

using namespace mocart::signal;

namespace {

constexpr double kRate = 100.0;

/// A deterministic test record: x[i] = sin(0.3 i) + 0.01 i^1.5 + 0.5 cos(2.1 i), i = 0 .. 59.
std::vector<double> testRecord() {
  std::vector<double> x;
  for (int i = 0; i < 60; ++i) x.push_back(std::sin(0.3 * i) + 0.01 * std::pow(i, 1.5) + 0.5 * std::cos(2.1 * i));
  return x;
}

}  // namespace

TEST(ButterworthHighpass, GainIsZeroAtDcHalfPowerAtCutoffAndOneAtHighFrequency) {
  const Sos sos = butterworthHighpass(4, 5.0, kRate);
  ASSERT_EQ(sos.size(), 2u);  // order 4: two sections
  EXPECT_NEAR(std::abs(response(sos, 0.0, kRate)), 0.0, 1e-12);
  // -3.01 dB per pass at the cut-off (1/sqrt 2), -6.02 dB after the forward-backward pass (amplitude 1/2).
  EXPECT_NEAR(std::abs(response(sos, 5.0, kRate)), 1.0 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(std::sqrt(zeroPhasePowerGain(sos, 5.0, kRate)), 0.5, 1e-9);
  EXPECT_NEAR(std::abs(response(sos, 50.0, kRate)), 1.0, 1e-12);  // unit gain at Nyquist by design
  EXPECT_NEAR(std::abs(response(sos, 40.0, kRate)), 1.0, 1e-6);
}

TEST(ButterworthHighpass, MagnitudeMatchesScipyDesign) {
  // scipy: abs(sosfreqz(butter(4, 5, 'highpass', fs=100, output='sos'), [0.5, 2, 10], fs=100)).
  const Sos s4 = butterworthHighpass(4, 5.0, kRate);
  EXPECT_NEAR(std::abs(response(s4, 0.5, kRate)), 0.0000967770, 1e-9);
  EXPECT_NEAR(std::abs(response(s4, 2.0, kRate)), 0.0248898909, 1e-9);
  EXPECT_NEAR(std::abs(response(s4, 10.0, kRate)), 0.9984098980, 1e-9);
  // Odd order (a first-order section): butter(3, 2, 'highpass', fs=100) at 0.5, 2, 5 Hz.
  const Sos s3 = butterworthHighpass(3, 2.0, kRate);
  ASSERT_EQ(s3.size(), 2u);
  EXPECT_NEAR(std::abs(response(s3, 0.5, kRate)), 0.0155653348, 1e-9);
  EXPECT_NEAR(std::abs(response(s3, 2.0, kRate)), 0.7071067812, 1e-9);
  EXPECT_NEAR(std::abs(response(s3, 5.0, kRate)), 0.9980414755, 1e-9);
}

TEST(ButterworthHighpass, RejectsCutoffOutsideTheBandAndBadOrders) {
  EXPECT_THROW(butterworthHighpass(4, 50.0, kRate), std::invalid_argument);  // at Nyquist
  EXPECT_THROW(butterworthHighpass(4, 0.0, kRate), std::invalid_argument);
  EXPECT_THROW(butterworthHighpass(0, 5.0, kRate), std::invalid_argument);
  EXPECT_THROW(butterworthHighpass(17, 5.0, kRate), std::invalid_argument);
}

TEST(ZeroPhase, MatchesScipySosfiltfiltWithOddPadding) {
  // scipy.signal.sosfiltfilt(sos, x) (padtype 'odd', padlen 15 for two full sections) at samples 0, 1, 7, 30, 58, 59.
  const std::vector<double> x = testRecord();
  const Sos s4 = butterworthHighpass(4, 5.0, kRate);
  EXPECT_EQ(defaultPadding(s4), 15);
  const std::vector<double> y = zeroPhase(s4, x);
  ASSERT_EQ(y.size(), x.size());
  const double tol = 1e-9;
  EXPECT_NEAR(y[0], -0.056334090058, tol);
  EXPECT_NEAR(y[1], -0.589680536913, tol);
  EXPECT_NEAR(y[7], 0.121521772558, tol);
  EXPECT_NEAR(y[30], 0.655207722924, tol);
  EXPECT_NEAR(y[58], -0.593720243920, tol);
  EXPECT_NEAR(y[59], -0.079829067020, tol);
  // Order 3, 2 Hz: padlen 3 * (2 * 2 + 1 - 1) = 12 (the first-order section's b2 = a2 = 0).
  const Sos s3 = butterworthHighpass(3, 2.0, kRate);
  EXPECT_EQ(defaultPadding(s3), 12);
  const std::vector<double> y3 = zeroPhase(s3, x);
  EXPECT_NEAR(y3[0], 0.143780892671, tol);
  EXPECT_NEAR(y3[30], 0.865116947980, tol);
  EXPECT_NEAR(y3[59], -0.064389303428, tol);
}

TEST(ZeroPhase, RemovesARampWithoutLagAndKeepsAFastSineInPhase) {
  // A ramp (slow drift) plus a 20 Hz sine: the ramp is gone (a high-pass of order >= 2 rejects it), the sine
  // passes with gain |H(20)|^2 and no phase shift (peaks stay on the same samples).
  const Sos sos = butterworthHighpass(4, 5.0, kRate);
  std::vector<double> x;
  for (int i = 0; i < 2000; ++i) x.push_back(0.003 * i + std::sin(2 * 3.14159265358979323846 * 20.0 * i / kRate));
  const std::vector<double> y = zeroPhase(sos, x);
  const double g = std::norm(response(sos, 20.0, kRate));
  for (int i = 200; i < 1800; ++i)
    ASSERT_NEAR(y[i], g * std::sin(2 * 3.14159265358979323846 * 20.0 * i / kRate), 1e-6) << i;
}

TEST(ZeroPhase, NeedsMoreSamplesThanThePadding) {
  const Sos sos = butterworthHighpass(4, 5.0, kRate);
  EXPECT_THROW(zeroPhase(sos, std::vector<double>(15, 1.0)), std::invalid_argument);
  EXPECT_EQ(zeroPhase(sos, std::vector<double>(16, 1.0)).size(), 16u);
}

TEST(Welch, WhiteNoiseGivesTheFlatOneSidedLevelTwoVarianceOverRate) {
  // Variance 0.25 at 100 Hz: one-sided density 2 * 0.25 / 100 = 0.005 per Hz (two-sided would be 0.0025).
  mocart::sim::Rng rng(11, 0);
  const double sd = 0.5;
  std::vector<double> x(200000);
  for (double& v : x) v = sd * rng.normal();
  const Spectrum s = welch(x, kRate, 256);
  ASSERT_EQ(s.f_hz.size(), 129u);
  EXPECT_DOUBLE_EQ(s.f_hz.back(), 50.0);
  EXPECT_EQ(s.segments, 1561);  // (200000 - 256) / 128 + 1
  const double level = 2 * sd * sd / kRate;
  double mean = 0.0, integral = 0.0;
  for (size_t k = 1; k + 1 < s.density.size(); ++k) {
    mean += s.density[k];
    EXPECT_NEAR(s.density[k], level, 0.2 * level) << s.f_hz[k];  // one bin: ~1561 segments, s.d. ~3.5 %
  }
  mean /= static_cast<double>(s.density.size() - 2);
  EXPECT_NEAR(mean, level, 0.01 * level);  // 127 bins averaged: s.d. ~0.3 %
  for (size_t k = 0; k + 1 < s.density.size(); ++k)
    integral += 0.5 * (s.density[k] + s.density[k + 1]) * (s.f_hz[k + 1] - s.f_hz[k]);
  EXPECT_NEAR(integral, sd * sd, 0.02 * sd * sd);  // the integral is the variance
}

TEST(Welch, ASinePeaksInItsBinWithItsPower) {
  // A sine of amplitude A on a bin centre: the one-sided density summed over the bins times the bin width is A^2/2.
  std::vector<double> x;
  const double a = 0.002, f = 12.5;  // 12.5 Hz = bin 32 of 256 at 100 Hz
  for (int i = 0; i < 4096; ++i) x.push_back(a * std::sin(2 * 3.14159265358979323846 * f * i / kRate));
  const Spectrum s = welch(x, kRate, 256);
  size_t peak = 0;
  for (size_t k = 0; k < s.density.size(); ++k)
    if (s.density[k] > s.density[peak]) peak = k;
  EXPECT_EQ(peak, 32u);
  double power = 0.0;
  for (double d : s.density) power += d * kRate / 256.0;
  EXPECT_NEAR(power, a * a / 2, 1e-3 * a * a / 2);
}

TEST(Welch, PooledRecordsWeighTheirSegmentsAndSkipShortOnes) {
  const std::vector<double> ones(512, 1.0), alt = [] {
    std::vector<double> v(256);
    for (size_t i = 0; i < v.size(); ++i) v[i] = (i % 2) ? 1.0 : -1.0;
    return v;
  }();
  const Spectrum p = welchPooled({ones, alt, std::vector<double>(100, 3.0)}, kRate, 256);
  EXPECT_EQ(p.segments, 3 + 1);  // 512 samples: 3 segments; 256: 1; 100: too short
  const Spectrum a = welch(alt, kRate, 256);
  EXPECT_NEAR(p.density.back(), a.density.back() / 4.0, 1e-12);  // the constant record adds nothing
  EXPECT_EQ(welchPooled({std::vector<double>(10, 0.0)}, kRate, 256).segments, 0);
  EXPECT_THROW(welch(std::vector<double>(10, 0.0), kRate, 256), std::invalid_argument);
}

TEST(Welch, MatchesScipyWelchDefaults) {
  // scipy.signal.welch(x, fs=100, nperseg=64) (Hann, 50 % overlap, constant detrend, one-sided density) of
  // x[i] = sin(0.3 i) + 0.01 i^1.5 + 0.5 cos(2.1 i), i = 0 .. 599, at bins 0, 1, 5, 10, 32.
  std::vector<double> x;
  for (int i = 0; i < 600; ++i) x.push_back(std::sin(0.3 * i) + 0.01 * std::pow(i, 1.5) + 0.5 * std::cos(2.1 * i));
  const Spectrum s = welch(x, kRate, 64);
  ASSERT_EQ(s.density.size(), 33u);
  EXPECT_EQ(s.segments, 17);  // (600 - 64) / 32 + 1
  const double expected[][2] = {{0, 3.754536851174e-03},
                                {1, 3.226961489873e+00},
                                {5, 4.135796847169e-04},
                                {10, 5.794266955623e-06},
                                {32, 3.188093351566e-09}};
  for (const auto& [k, v] : expected) EXPECT_NEAR(s.density[static_cast<size_t>(k)], v, 1e-9 * v) << "bin " << k;
}
