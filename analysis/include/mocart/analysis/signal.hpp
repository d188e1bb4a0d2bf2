// Signal processing for the vibration measurement (docs/vibration.md): a Butterworth high-pass filter as
// second-order sections (bilinear transform), zero-phase filtering (forward and backward, odd reflection padding
// and steady-state initial conditions, as scipy.signal.sosfiltfilt does) and Welch's power spectral density (Hann
// window, 50 % overlap, one-sided, as scipy.signal.welch's defaults). Pure functions of their arguments.
#pragma once

#include <complex>
#include <vector>

namespace mocart::signal {

/// One second-order section: H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;
  double a1 = 0.0, a2 = 0.0;
};
/// A cascade of sections (applied in order).
using Sos = std::vector<Biquad>;

/// A Butterworth high-pass filter of the given order (1..16) and cut-off (-3 dB per pass), designed on the analog
/// prototype with the cut-off pre-warped and mapped by the bilinear transform; ceil(order / 2) sections, unit gain
/// at the Nyquist frequency. std::invalid_argument unless 0 < cutoff_hz < rate_hz / 2 and the order is in range.
Sos butterworthHighpass(int order, double cutoff_hz, double rate_hz);

/// The cascade's frequency response at f_hz (one pass).
std::complex<double> response(const Sos& sos, double f_hz, double rate_hz);
/// |response|^2 twice over: the power gain of zero-phase (forward-backward) filtering, |H|^4.
double zeroPhasePowerGain(const Sos& sos, double f_hz, double rate_hz);

/// One causal pass from rest (zero initial state).
std::vector<double> filter(const Sos& sos, const std::vector<double>& x);

/// The samples at each end of zeroPhase's input that its odd reflection pads with by default (scipy's padlen):
/// 3 * (2 * sections + 1), fewer zeros at z = 0.
int defaultPadding(const Sos& sos);

/// Zero-phase filtering: the signal padded at each end with its odd reflection about the end sample (pad samples,
/// -1 = defaultPadding; at most x.size() - 1), filtered forward from the steady state of its first sample, then
/// backward from the steady state of the last, the padding removed. The same length as x; std::invalid_argument if
/// x is shorter than pad + 1 samples.
std::vector<double> zeroPhase(const Sos& sos, const std::vector<double>& x, int pad = -1);

/// A power spectral density estimate.
struct Spectrum {
  std::vector<double> f_hz;     ///< 0 .. rate / 2, segment / 2 + 1 bins
  std::vector<double> density;  ///< one-sided density, unit^2 / Hz (its integral over f_hz is the variance)
  int segments = 0;             ///< segments averaged
};

/// Welch's method: segments of `segment` samples (Hann window, periodic), overlapping by half, each with its mean
/// removed, their periodograms averaged; one-sided (the bins between 0 and Nyquist doubled), density scaling
/// (1 / (rate * sum of the window squared)). White noise of variance s^2 gives the flat level 2 s^2 / rate.
/// std::invalid_argument if segment < 2 or x is shorter than one segment.
Spectrum welch(const std::vector<double>& x, double rate_hz, int segment);

/// Welch spectra of several records (runs of one signal) combined: each record's segments counted, the
/// densities averaged over all segments. Records shorter than a segment are skipped; an empty Spectrum (no bins,
/// segments 0) if none is long enough.
Spectrum welchPooled(const std::vector<std::vector<double>>& records, double rate_hz, int segment);

}  // namespace mocart::signal
