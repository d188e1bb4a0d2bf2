#include "mocart/analysis/signal.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace mocart::signal {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// The section's steady state (transposed direct form II) for a constant input of 1: its output is then the DC gain.
void steadyState(const Biquad& s, double& z0, double& z1) {
  const double den = 1.0 + s.a1 + s.a2;
  const double g = den != 0.0 ? (s.b0 + s.b1 + s.b2) / den : 0.0;
  z1 = s.b2 - s.a2 * g;
  z0 = s.b1 - s.a1 * g + z1;
}

double dcGain(const Biquad& s) {
  const double den = 1.0 + s.a1 + s.a2;
  return den != 0.0 ? (s.b0 + s.b1 + s.b2) / den : 0.0;
}

/// One pass in place, each section started from its steady state for a constant input x0 (x0 = 0: from rest).
void pass(const Sos& sos, std::vector<double>& x, double x0) {
  double scale = x0;
  for (const Biquad& s : sos) {
    double z0 = 0.0, z1 = 0.0;
    steadyState(s, z0, z1);
    z0 *= scale, z1 *= scale;
    scale *= dcGain(s);
    for (double& v : x) {
      const double in = v;
      const double y = s.b0 * in + z0;
      z0 = s.b1 * in - s.a1 * y + z1;
      z1 = s.b2 * in - s.a2 * y;
      v = y;
    }
  }
}

/// The discrete Fourier transform of a real record (radix-2 FFT for a power of two, else the direct sum).
std::vector<std::complex<double>> dft(const std::vector<double>& x) {
  const size_t n = x.size();
  std::vector<std::complex<double>> a(x.begin(), x.end());
  if (n && (n & (n - 1)) == 0) {
    for (size_t i = 1, j = 0; i < n; ++i) {
      size_t bit = n >> 1;
      for (; j & bit; bit >>= 1) j ^= bit;
      j ^= bit;
      if (i < j) std::swap(a[i], a[j]);
    }
    for (size_t len = 2; len <= n; len <<= 1) {
      const double ang = -2.0 * kPi / static_cast<double>(len);
      const std::complex<double> wl(std::cos(ang), std::sin(ang));
      for (size_t i = 0; i < n; i += len) {
        std::complex<double> w(1.0, 0.0);
        for (size_t k = 0; k < len / 2; ++k) {
          const std::complex<double> u = a[i + k], v = a[i + k + len / 2] * w;
          a[i + k] = u + v;
          a[i + k + len / 2] = u - v;
          w *= wl;
        }
      }
    }
    return a;
  }
  std::vector<std::complex<double>> out(n);
  for (size_t k = 0; k < n; ++k) {
    std::complex<double> acc(0.0, 0.0);
    for (size_t t = 0; t < n; ++t) {
      const double ang = -2.0 * kPi * static_cast<double>((k * t) % n) / static_cast<double>(n);
      acc += x[t] * std::complex<double>(std::cos(ang), std::sin(ang));
    }
    out[k] = acc;
  }
  return out;
}

}  // namespace

Sos butterworthHighpass(int order, double cutoff_hz, double rate_hz) {
  if (order < 1 || order > 16)
    throw std::invalid_argument("Butterworth high-pass: order " + std::to_string(order) + " (expected 1 to 16)");
  if (!(rate_hz > 0.0) || !(cutoff_hz > 0.0) || !(cutoff_hz < rate_hz / 2.0))
    throw std::invalid_argument("Butterworth high-pass: cut-off " + std::to_string(cutoff_hz) + " Hz at " +
                                std::to_string(rate_hz) + " Hz (expected 0 < cut-off < rate / 2)");
  const double fs2 = 2.0 * rate_hz;
  const double wa = fs2 * std::tan(kPi * cutoff_hz / rate_hz);  // pre-warped analog cut-off, rad/s
  Sos sos;
  // Analog low-pass prototype poles exp(i pi (2k + n + 1) / 2n); the high-pass has poles wa / p and n zeros at s = 0,
  // which the bilinear transform z = (fs2 + s) / (fs2 - s) maps to z = 1.
  auto digitalPole = [&](int k) {
    const std::complex<double> p = std::polar(1.0, kPi * (2.0 * k + order + 1) / (2.0 * order));
    const std::complex<double> s = wa / p;
    return (fs2 + s) / (fs2 - s);
  };
  for (int k = 0; k < order / 2; ++k) {
    const std::complex<double> z = digitalPole(k);
    Biquad b;
    b.a1 = -2.0 * z.real();
    b.a2 = std::norm(z);
    // Unit gain at Nyquist (z = -1): numerator (1 - z^-1)^2 gives 4 there, the denominator 1 - a1 + a2.
    const double g = (1.0 - b.a1 + b.a2) / 4.0;
    b.b0 = g, b.b1 = -2.0 * g, b.b2 = g;
    sos.push_back(b);
  }
  if (order % 2) {
    const double z = digitalPole(order / 2).real();  // the real pole
    Biquad b;
    b.a1 = -z;
    const double g = (1.0 + z) / 2.0;
    b.b0 = g, b.b1 = -g, b.b2 = 0.0;
    sos.push_back(b);
  }
  return sos;
}

std::complex<double> response(const Sos& sos, double f_hz, double rate_hz) {
  const std::complex<double> zi = std::polar(1.0, -2.0 * kPi * f_hz / rate_hz);  // z^-1
  std::complex<double> h(1.0, 0.0);
  for (const Biquad& s : sos) h *= (s.b0 + zi * (s.b1 + zi * s.b2)) / (1.0 + zi * (s.a1 + zi * s.a2));
  return h;
}

double zeroPhasePowerGain(const Sos& sos, double f_hz, double rate_hz) {
  const double g = std::norm(response(sos, f_hz, rate_hz));
  return g * g;
}

std::vector<double> filter(const Sos& sos, const std::vector<double>& x) {
  std::vector<double> y = x;
  pass(sos, y, 0.0);
  return y;
}

int defaultPadding(const Sos& sos) {
  int zb = 0, za = 0;
  for (const Biquad& s : sos) {
    zb += s.b2 == 0.0;
    za += s.a2 == 0.0;
  }
  return 3 * (2 * static_cast<int>(sos.size()) + 1 - std::min(zb, za));
}

std::vector<double> zeroPhase(const Sos& sos, const std::vector<double>& x, int pad) {
  const int p = pad < 0 ? defaultPadding(sos) : pad;
  const size_t n = x.size();
  if (n < static_cast<size_t>(p) + 1)
    throw std::invalid_argument("zero-phase filter: " + std::to_string(n) + " samples, padding " + std::to_string(p) +
                                " (expected at least padding + 1 samples)");
  if (n == 0) return {};
  std::vector<double> e;
  e.reserve(n + 2 * p);
  for (int i = p; i >= 1; --i) e.push_back(2.0 * x[0] - x[i]);
  e.insert(e.end(), x.begin(), x.end());
  for (int i = 1; i <= p; ++i) e.push_back(2.0 * x[n - 1] - x[n - 1 - i]);
  pass(sos, e, e.front());
  std::reverse(e.begin(), e.end());
  pass(sos, e, e.front());
  std::reverse(e.begin(), e.end());
  return std::vector<double>(e.begin() + p, e.begin() + p + static_cast<std::ptrdiff_t>(n));
}

Spectrum welch(const std::vector<double>& x, double rate_hz, int segment) {
  if (segment < 2) throw std::invalid_argument("Welch: segment of " + std::to_string(segment) + " samples (< 2)");
  if (x.size() < static_cast<size_t>(segment))
    throw std::invalid_argument("Welch: " + std::to_string(x.size()) + " samples, shorter than one segment of " +
                                std::to_string(segment));
  if (!(rate_hz > 0.0)) throw std::invalid_argument("Welch: sample rate " + std::to_string(rate_hz) + " Hz (<= 0)");
  const size_t m = static_cast<size_t>(segment);
  std::vector<double> w(m);
  double w2 = 0.0;
  for (size_t i = 0; i < m; ++i) {
    w[i] = 0.5 - 0.5 * std::cos(2.0 * kPi * static_cast<double>(i) / static_cast<double>(m));
    w2 += w[i] * w[i];
  }
  const size_t step = m - m / 2;
  const size_t bins = m / 2 + 1;
  Spectrum s;
  s.density.assign(bins, 0.0);
  std::vector<double> seg(m);
  for (size_t start = 0; start + m <= x.size(); start += step) {
    double mean = 0.0;
    for (size_t i = 0; i < m; ++i) mean += x[start + i];
    mean /= static_cast<double>(m);
    for (size_t i = 0; i < m; ++i) seg[i] = (x[start + i] - mean) * w[i];
    const auto f = dft(seg);
    for (size_t k = 0; k < bins; ++k) s.density[k] += std::norm(f[k]);
    ++s.segments;
  }
  const double scale = 1.0 / (rate_hz * w2 * s.segments);
  s.f_hz.resize(bins);
  for (size_t k = 0; k < bins; ++k) {
    s.density[k] *= scale;
    const bool nyquist = (m % 2 == 0) && k == bins - 1;
    if (k != 0 && !nyquist) s.density[k] *= 2.0;
    s.f_hz[k] = static_cast<double>(k) * rate_hz / static_cast<double>(m);
  }
  return s;
}

Spectrum welchPooled(const std::vector<std::vector<double>>& records, double rate_hz, int segment) {
  Spectrum out;
  for (const auto& r : records) {
    if (segment < 2 || r.size() < static_cast<size_t>(segment)) continue;
    const Spectrum s = welch(r, rate_hz, segment);
    if (out.segments == 0) {
      out.f_hz = s.f_hz;
      out.density.assign(s.density.size(), 0.0);
    }
    for (size_t k = 0; k < s.density.size(); ++k) out.density[k] += s.density[k] * s.segments;
    out.segments += s.segments;
  }
  for (double& d : out.density) d /= out.segments;
  return out;
}

}  // namespace mocart::signal
