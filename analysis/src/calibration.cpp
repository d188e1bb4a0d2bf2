#include "mocart/analysis/calibration.hpp"

#include "mocart/core/geometry.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>

namespace mocart::tools::calibrate {

double meanOf(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

double sampleSd(const std::vector<double>& v) {
  if (v.size() < 2) return kNaN;
  const double m = meanOf(v);
  double s2 = 0;
  for (double x : v) s2 += (x - m) * (x - m);
  return std::sqrt(s2 / static_cast<double>(v.size() - 1));
}

std::string baseName(const std::string& p) {
  const auto k = p.find_last_of('/');
  return k == std::string::npos ? p : p.substr(k + 1);
}

namespace {

bool truthClosed(const Session& s) {
  if (s.truth.size() < 2) return false;
  const TruthPose& a = s.truth.front();
  const TruthPose& b = s.truth.back();
  const double gap = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  return gap <= std::max(0.05, 0.01 * std::abs(b.distance_m - a.distance_m));
}

}  // namespace

bool isClosed(const Session& s, bool assume) { return s.closed || assume || truthClosed(s); }

namespace {

/// Encoder counts at time t (linear between samples), as doubles.
struct CountsAt {
  const std::vector<EncoderSample>& e;
  size_t i = 0;
  bool at(int64_t t, double& l, double& r) {
    if (e.empty() || t < e.front().time_us || t > e.back().time_us) return false;
    while (i + 1 < e.size() && e[i + 1].time_us < t) ++i;
    while (i > 0 && e[i].time_us > t) --i;
    const EncoderSample& a = e[i];
    const EncoderSample& b = e[std::min(i + 1, e.size() - 1)];
    const double u =
        b.time_us > a.time_us ? static_cast<double>(t - a.time_us) / static_cast<double>(b.time_us - a.time_us) : 0.0;
    l = static_cast<double>(a.left_count) + u * static_cast<double>(b.left_count - a.left_count);
    r = static_cast<double>(a.right_count) + u * static_cast<double>(b.right_count - a.right_count);
    return true;
  }
};

/// Gyro bias: mean rate while the encoders stand still before the first and after the last motion; linear in time
/// between the two when both are at least min_s long.
struct BiasModel {
  double b0 = 0, b1 = 0;
  int64_t t0 = 0, t1 = 1;
  bool ok = false;
  double at(int64_t t) const {
    if (t1 <= t0) return b0;
    const double u = std::clamp(static_cast<double>(t - t0) / static_cast<double>(t1 - t0), 0.0, 1.0);
    return b0 + u * (b1 - b0);
  }
};

double rateOf(const GyroSample& g) {
  return std::isfinite(g.delta_angle_rad) ? g.delta_angle_rad / g.dt_s : g.yaw_rate_radps;
}
bool usable(const GyroSample& g) { return g.valid && g.dt_s > 0 && g.dt_s < 1.0 && std::isfinite(rateOf(g)); }

BiasModel standstillBias(const Session& s, double min_s) {
  BiasModel m;
  const auto& e = s.encoders;
  if (e.size() < 2) return m;
  size_t first = 0, last = e.size() - 1;
  while (first + 1 < e.size() && e[first + 1].left_count == e[0].left_count &&
         e[first + 1].right_count == e[0].right_count)
    ++first;
  while (last > 0 && e[last - 1].left_count == e.back().left_count && e[last - 1].right_count == e.back().right_count)
    --last;
  auto meanRate = [&](int64_t a, int64_t b, double& out) {
    double sum = 0, dt = 0;
    for (const GyroSample& g : s.gyro) {
      if (g.time_us <= a || g.time_us > b || !usable(g)) continue;
      sum += rateOf(g) * g.dt_s;
      dt += g.dt_s;
    }
    if (dt < min_s) return false;
    out = sum / dt;
    return true;
  };
  const bool start = meanRate(e.front().time_us, e[first].time_us, m.b0);
  const bool end = last > first && meanRate(e[last].time_us, e.back().time_us, m.b1);
  m.t0 = e[first].time_us;
  m.t1 = e[last].time_us;
  if (start && !end) m.b1 = m.b0;
  if (end && !start) m.b0 = m.b1;
  m.ok = start || end;
  return m;
}

/// acc += the gyro's angle over the session, less the bias.
void addBiasCorrectedAngle(const Session& s, const BiasModel& bias, double& acc) {
  for (const GyroSample& g : s.gyro)
    if (usable(g)) acc += (rateOf(g) - bias.at(g.time_us)) * g.dt_s;
}

}  // namespace

Replay replayWheels(const Session& s, const WheelGeometry& g) {
  double distance = 0, turned = 0;
  Planar p;
  for (size_t i = 1; i < s.encoders.size(); ++i) {
    const auto& a = s.encoders[i - 1];
    const auto& b = s.encoders[i];
    const BodyIncrement inc =
        bodyIncrement(wheelTravel(b.left_count - a.left_count, b.right_count - a.right_count, g), g.separation_m);
    p = deadReckonStep(p, inc.ds_m, inc.dyaw_rad);
    distance += inc.ds_m;
    turned += std::abs(inc.dyaw_rad);
  }
  return {p.x_m, p.y_m, p.yaw_rad, distance, turned};
}

Replay replayGyro(const Session& s, const WheelGeometry& g, const GyroCalibration& cal, double min_still_s) {
  GyroOdometry odo(g, GyroBiasConfig{min_still_s}, cal);
  size_t k = 0;
  CartPose last;
  double prev_yaw = 0, turned = 0;
  for (const EncoderSample& e : s.encoders) {
    while (k < s.gyro.size() && s.gyro[k].time_us <= e.time_us) odo.addGyro(s.gyro[k++]);
    last = odo.update(e);
    turned += std::abs(last.yaw_rad - prev_yaw);
    prev_yaw = last.yaw_rad;
  }
  return {last.x_m, last.y_m, last.yaw_rad, last.distance_m, turned};
}

Reference referenceEnd(const Session& s, bool assume_closed) {
  Reference r;
  if (!s.truth.empty()) {
    const TruthPose& a = s.truth.front();
    const TruthPose& t = s.truth.back();
    r = {true, t.x_m, t.y_m, t.yaw_rad, std::abs(t.distance_m - a.distance_m)};
    if (!(r.length_m > 0)) r.length_m = s.path_length_m;
  } else if (isClosed(s, assume_closed)) {
    r.known = true;
    r.length_m = s.path_length_m;
  }
  return r;
}

WheelGeometry applyRatio(const WheelGeometry& g, double ratio, double wheelbase) {
  WheelGeometry o = g;
  const double da = 0.5 * (g.left_diameter_m + g.right_diameter_m);
  o.right_diameter_m = 2.0 * da / (1.0 + 1.0 / ratio);
  o.left_diameter_m = 2.0 * da / (1.0 + ratio);
  o.separation_m = g.separation_m * wheelbase;
  return o;
}

std::pair<double, double> umbmark(double x_cw, double x_ccw, double side_m, double separation_m) {
  const double alpha = (x_cw + x_ccw) / (-4.0 * side_m);
  const double beta = (x_cw - x_ccw) / (-4.0 * side_m);
  const double eb = (kPi / 2.0) / (kPi / 2.0 - alpha);
  if (std::abs(beta) < 1e-12) return {1.0, eb};
  const double R = (side_m / 2.0) / std::sin(beta / 2.0);
  return {(R + separation_m / 2.0) / (R - separation_m / 2.0), eb};
}

namespace {

/// The loops' end-position residuals (x, y per loop) with E_d = exp(p(0)), E_b = exp(p(1)).
Eigen::VectorXd loopResiduals(const std::vector<Session>& loops, const std::vector<Reference>& refs,
                              const WheelGeometry& g, const Eigen::Vector2d& p) {
  const WheelGeometry gg = applyRatio(g, std::exp(p(0)), std::exp(p(1)));
  Eigen::VectorXd r(2 * loops.size());
  for (size_t i = 0; i < loops.size(); ++i) {
    const Replay e = replayWheels(loops[i], gg);
    r(2 * i) = e.x_m - refs[i].x_m;
    r(2 * i + 1) = e.y_m - refs[i].y_m;
  }
  return r;
}

/// The residuals' Jacobian by forward differences at p (r: the residuals at p).
Eigen::MatrixXd loopJacobian(const std::vector<Session>& loops, const std::vector<Reference>& refs,
                             const WheelGeometry& g, const Eigen::Vector2d& p, const Eigen::VectorXd& r) {
  const double h = 1e-6;
  Eigen::MatrixXd J(r.size(), 2);
  for (int k = 0; k < 2; ++k) {
    Eigen::Vector2d dp = p;
    dp(k) += h;
    J.col(k) = (loopResiduals(loops, refs, g, dp) - r) / h;
  }
  return J;
}

/// UMBmark's closed form when every loop is an L x L square (scenario square_<L>m_cw/ccw) in both directions.
void umbmarkCrossCheck(const std::vector<Session>& loops, const std::vector<Reference>& refs, const WheelGeometry& g,
                       LoopFit& f) {
  std::vector<double> xcw, xccw;
  double side = 0;
  for (size_t i = 0; i < loops.size(); ++i) {
    const std::string& n = loops[i].scenario;
    if (n.rfind("square_", 0) != 0) return;
    const char* num = n.c_str() + 7;
    char* end = nullptr;
    const double L = std::strtod(num, &end);
    if (end == num || (side > 0 && L != side)) return;
    side = L;
    const Replay e = replayWheels(loops[i], g);
    (loops[i].direction > 0 ? xcw : xccw).push_back(refs[i].x_m - e.x_m);
  }
  if (xcw.empty() || xccw.empty()) return;
  f.umbmark = true;
  std::tie(f.umb_ratio, f.umb_wheelbase) = umbmark(meanOf(xcw), meanOf(xccw), side, g.separation_m);
}

}  // namespace

LoopFit closeLoops(const std::vector<Session>& loops, const WheelGeometry& g, bool assume_closed) {
  std::vector<Reference> refs;
  for (const Session& s : loops) refs.push_back(referenceEnd(s, assume_closed));
  LoopFit f;
  f.loops = static_cast<int>(loops.size());
  Eigen::Vector2d p(0, 0);
  Eigen::VectorXd r = loopResiduals(loops, refs, g, p);
  f.rms_before_m = std::sqrt(r.squaredNorm() / static_cast<double>(loops.size()));
  for (int it = 0; it < 12; ++it) {
    const Eigen::MatrixXd J = loopJacobian(loops, refs, g, p, r);
    const Eigen::Vector2d step = J.colPivHouseholderQr().solve(-r);
    p += step;
    r = loopResiduals(loops, refs, g, p);
    if (step.norm() < 1e-9) break;
  }
  f.ratio = std::exp(p(0));
  f.wheelbase = std::exp(p(1));
  f.rms_after_m = std::sqrt(r.squaredNorm() / static_cast<double>(loops.size()));
  if (loops.size() >= 3) {
    // 1 sigma of log E_d (a relative s.d.) from the residuals: sigma^2 (J^T J)^-1, 2n residuals, 2 parameters.
    const Eigen::MatrixXd J = loopJacobian(loops, refs, g, p, r);
    const double s2 = r.squaredNorm() / static_cast<double>(r.size() - 2);
    const Eigen::Matrix2d cov = s2 * (J.transpose() * J).inverse();
    f.ratio_sd = std::sqrt(std::max(0.0, cov(0, 0)));
    f.wheelbase_sd = std::sqrt(std::max(0.0, cov(1, 1)));
  }
  umbmarkCrossCheck(loops, refs, g, f);
  return f;
}

double straightLength(const Session& s, double length_m) {
  if (length_m > 0) return length_m;
  if (s.truth.size() < 2) return kNaN;
  const TruthPose& a = s.truth.front();
  const TruthPose& b = s.truth.back();
  return std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
}

WheelGeometry applyScale(const WheelGeometry& g, double scale) {
  WheelGeometry o = g;
  o.left_diameter_m *= scale;
  o.right_diameter_m *= scale;
  o.separation_m *= scale;  // keeps the heading per tick: the loops fixed D/b, the straight run fixes D
  return o;
}

GyroTurn gyroTurn(const Session& s, bool assume_closed) {
  GyroTurn t;
  const BiasModel bias = standstillBias(s, 1.0);
  t.bias_known = bias.ok;
  addBiasCorrectedAngle(s, bias, t.angle_rad);
  if (s.truth.size() >= 2) {
    t.reference_known = true;
    t.reference_rad = s.truth.back().yaw_rad - s.truth.front().yaw_rad;
  } else if (isClosed(s, assume_closed)) {
    t.reference_known = true;
    t.turns = static_cast<int>(std::lround(std::abs(t.angle_rad) / (2 * kPi)));
    t.reference_rad = (t.angle_rad < 0 ? -1.0 : 1.0) * 2 * kPi * t.turns;
  }
  return t;
}

std::vector<int64_t> octaveFactors(int64_t n) {
  std::vector<int64_t> m;
  for (int64_t k = 1; 9 * k <= n; k *= 2) m.push_back(k);
  return m;
}

std::vector<AllanPoint> allanDeviation(const std::vector<double>& rate, double tau0_s, const std::vector<int64_t>& ms) {
  // allantools' oadev on frequency data: phase x = [0, cumsum(y) * tau0], N = n + 1 phase points,
  // sigma^2(m) = sum_{i < N - 2m} (x[i+2m] - 2 x[i+m] + x[i])^2 / (2 (m tau0)^2 (N - 2m)).
  std::vector<double> x(rate.size() + 1, 0.0);
  for (size_t i = 0; i < rate.size(); ++i) x[i + 1] = x[i] + rate[i] * tau0_s;
  const int64_t N = static_cast<int64_t>(x.size());
  std::vector<AllanPoint> out;
  for (int64_t m : ms) {
    if (m < 1 || N - 2 * m < 1) continue;
    double sum = 0;
    for (int64_t i = 0; i < N - 2 * m; ++i) {
      const double d = x[i + 2 * m] - 2 * x[i + m] + x[i];
      sum += d * d;
    }
    const double tau = static_cast<double>(m) * tau0_s;
    out.push_back({tau, std::sqrt(sum / (2 * tau * tau * static_cast<double>(N - 2 * m))), m});
  }
  return out;
}

AllanFit fitAllan(std::vector<AllanPoint> pts) {
  AllanFit f;
  f.points = std::move(pts);
  if (f.points.size() < 3) return f;
  size_t imin = 0;
  for (size_t i = 1; i < f.points.size(); ++i)
    if (f.points[i].adev < f.points[imin].adev) imin = i;
  f.bias_instability_radps = f.points[imin].adev / 0.664;
  f.tau_min_s = f.points[imin].tau_s;
  // Each line fitted in log space with its slope fixed, after removing the other line's share (two passes).
  double N = 0, K = 0;
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<double> ln, lk;
    for (size_t i = 0; i < f.points.size(); ++i) {
      const double t = f.points[i].tau_s, s2 = f.points[i].adev * f.points[i].adev;
      if (i < imin && t <= std::max(1.0, f.points[0].tau_s)) {
        const double rest = s2 - K * K * t / 3.0;
        if (rest > 0) ln.push_back(0.5 * std::log(rest * t));
      }
      if (i > imin) {
        const double rest = s2 - N * N / t;
        if (rest > 0) lk.push_back(0.5 * std::log(rest * 3.0 / t));
      }
    }
    N = ln.empty() ? 0.0 : std::exp(meanOf(ln));
    K = lk.empty() ? 0.0 : std::exp(meanOf(lk));
  }
  f.arw_rad_per_sqrt_s = N;
  f.rrw_radps_per_sqrt_s = K;
  return f;
}

Standstill longestStandstill(const Session& s) {
  const auto& e = s.encoders;
  size_t best_a = 0, best_b = 0, a = 0;
  for (size_t i = 1; i <= e.size(); ++i) {
    const bool moved =
        i == e.size() || e[i].left_count != e[i - 1].left_count || e[i].right_count != e[i - 1].right_count;
    if (moved) {
      if (e[i - 1].time_us - e[a].time_us > e[best_b].time_us - e[best_a].time_us) best_a = a, best_b = i - 1;
      a = i;
    }
  }
  Standstill still;
  for (const GyroSample& g : s.gyro) {
    if (g.time_us <= e[best_a].time_us || g.time_us > e[best_b].time_us || !usable(g)) continue;
    still.rate.push_back(rateOf(g));
    still.dt_s.push_back(g.dt_s);
  }
  still.duration_s = std::accumulate(still.dt_s.begin(), still.dt_s.end(), 0.0);
  return still;
}

AllanFit allanOf(const Standstill& still) {
  std::vector<double> sorted = still.dt_s;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double tau0 = sorted[sorted.size() / 2];
  const std::vector<double>& rate = still.rate;
  AllanFit f = fitAllan(allanDeviation(rate, tau0, octaveFactors(static_cast<int64_t>(rate.size()))));
  f.mean_rate_radps = meanOf(rate);
  f.duration_s = still.duration_s;
  return f;
}

namespace {

double interpAt(const std::vector<double>& t, const std::vector<double>& v, double x) {
  if (x <= t.front()) return v.front();
  if (x >= t.back()) return v.back();
  const size_t i = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), x) - t.begin());
  const double u = (x - t[i - 1]) / (t[i] - t[i - 1]);
  return v[i - 1] + u * (v[i] - v[i - 1]);
}

}  // namespace

double referenceLag(const Session& s) {
  if (s.truth.size() < 10 || s.gyro.size() < 10) return 0.0;
  std::vector<double> tt, ty, gt, ga;
  for (const auto& p : s.truth) {
    if (!tt.empty() && static_cast<double>(p.time_us) * 1e-6 <= tt.back()) continue;
    tt.push_back(static_cast<double>(p.time_us) * 1e-6);
    ty.push_back(p.yaw_rad);
  }
  double acc = 0;
  for (const auto& g : s.gyro) {
    if (!usable(g) || (!gt.empty() && static_cast<double>(g.time_us) * 1e-6 <= gt.back())) continue;
    acc += rateOf(g) * g.dt_s;
    gt.push_back(static_cast<double>(g.time_us) * 1e-6);
    ga.push_back(acc);
  }
  if (tt.size() < 10 || gt.size() < 10) return 0.0;
  const double step = 0.1, span = 0.5, t0 = std::max(tt.front(), gt.front()) + 2.0;
  const double t1 = std::min(tt.back(), gt.back()) - 2.0;
  if (t1 - t0 < 5.0) return 0.0;
  std::vector<double> dg;
  for (double t = t0; t + span <= t1; t += step) dg.push_back(interpAt(gt, ga, t + span) - interpAt(gt, ga, t));
  double best = 0.0, best_c = -2.0;
  for (double lag = -2.0; lag <= 2.0 + 1e-9; lag += 0.01) {
    double sxy = 0, sxx = 0, syy = 0, sx = 0, sy = 0;
    size_t k = 0;
    for (double t = t0; t + span <= t1 && k < dg.size(); t += step, ++k) {
      const double d = interpAt(tt, ty, t + lag + span) - interpAt(tt, ty, t + lag);
      sxy += d * dg[k], sxx += d * d, syy += dg[k] * dg[k], sx += d, sy += dg[k];
    }
    const double n = static_cast<double>(k);
    const double c = (sxy - sx * sy / n) / std::sqrt(std::max(1e-30, (sxx - sx * sx / n) * (syy - sy * sy / n)));
    if (c > best_c) best_c = c, best = lag;
  }
  return best;
}

double alignReferences(std::vector<Session>& runs) {
  double lag_sum = 0;
  for (Session& s : runs) {
    const double lag = referenceLag(s);
    lag_sum += lag;
    for (auto& p : s.truth) p.time_us -= static_cast<int64_t>(std::llround(lag * 1e6));
  }
  return lag_sum / static_cast<double>(runs.size());
}

namespace {

/// The gyro's angle and the time it covers over (a, b], from index k on (k: moved to the first sample after a).
void addGyroWindow(const Session& s, int64_t a, int64_t b, size_t& k, ReferenceWindow& w) {
  while (k < s.gyro.size() && s.gyro[k].time_us <= a) ++k;
  for (size_t j = k; j < s.gyro.size() && s.gyro[j].time_us <= b; ++j) {
    if (!usable(s.gyro[j])) continue;
    w.gyro += rateOf(s.gyro[j]) * s.gyro[j].dt_s;
    w.dt += s.gyro[j].dt_s;
  }
}

}  // namespace

RunWindows referenceWindows(const Session& s, double window_s) {
  RunWindows out;
  const int64_t win = static_cast<int64_t>(window_s * 1e6);
  CountsAt counts{s.encoders};
  double l0 = 0, r0 = 0, l1 = 0, r1 = 0;
  size_t a = 0, k = 0;
  for (size_t b = 1; b < s.truth.size(); ++b) {
    if (s.truth[b].time_us - s.truth[a].time_us < win) continue;
    const TruthPose& A = s.truth[a];
    const TruthPose& Bp = s.truth[b];
    const bool gap = Bp.time_us - A.time_us > 3 * win;
    const bool ok = !gap && counts.at(A.time_us, l0, r0) && counts.at(Bp.time_us, l1, r1);
    if (ok) {
      const double mid = 0.5 * (A.yaw_rad + Bp.yaw_rad);
      // The chord along the mid heading, as the arc length (a constant-curvature step: chord = arc sinc(dyaw/2)).
      const double half = 0.5 * (Bp.yaw_rad - A.yaw_rad);
      const double arc = std::abs(half) > 1e-9 ? half / std::sin(half) : 1.0;
      const double ds = arc * ((Bp.x_m - A.x_m) * std::cos(mid) + (Bp.y_m - A.y_m) * std::sin(mid));
      ReferenceWindow w{l1 - l0, r1 - r0, ds, Bp.yaw_rad - A.yaw_rad, 0.0, 0.0};
      addGyroWindow(s, A.time_us, Bp.time_us, k, w);
      out.windows.push_back(w);
      out.distance_m += std::abs(ds);
      out.turned_rad += std::abs(w.dyaw);
    }
    a = b;
  }
  return out;
}

namespace {

constexpr double kMaxWindowedSd = 0.02;  // the windowed fit is used when its separation and gyro scale are this good

/// Gauss-Newton on (cL, cR, b): m per tick of each wheel and the separation; heading residuals weighted by b0/2
/// (a heading error as the wheel travel it takes).
void fitWheelWindows(const std::vector<ReferenceWindow>& ws, const WheelGeometry& g, ReferenceFit& f) {
  const double cl0 = kPi * g.left_diameter_m / g.counts_per_rev, cr0 = kPi * g.right_diameter_m / g.counts_per_rev;
  Eigen::Vector3d p(cl0, cr0, g.separation_m);
  const double wy = 0.5 * g.separation_m;
  const int n = static_cast<int>(ws.size());
  Eigen::VectorXd r(2 * n);
  Eigen::MatrixXd J(2 * n, 3);
  for (int it = 0; it < 20; ++it) {
    for (int i = 0; i < n; ++i) {
      const ReferenceWindow& w = ws[static_cast<size_t>(i)];
      r(2 * i) = 0.5 * (p(0) * w.nl + p(1) * w.nr) - w.ds;
      const double yaw = (p(1) * w.nr - p(0) * w.nl) / p(2);
      r(2 * i + 1) = wy * (yaw - w.dyaw);
      J.row(2 * i) << 0.5 * w.nl, 0.5 * w.nr, 0.0;
      J.row(2 * i + 1) << -wy * w.nl / p(2), wy * w.nr / p(2), -wy * yaw / p(2);
    }
    const Eigen::Vector3d step = J.colPivHouseholderQr().solve(-r);
    p += step;
    if (step.cwiseQuotient(p).cwiseAbs().maxCoeff() < 1e-12) break;
  }
  const double s2 = r.squaredNorm() / std::max(1, 2 * n - 3);
  const Eigen::Matrix3d cov = s2 * (J.transpose() * J).inverse();
  f.geometry = g;
  f.geometry.left_diameter_m = p(0) * g.counts_per_rev / kPi;
  f.geometry.right_diameter_m = p(1) * g.counts_per_rev / kPi;
  f.geometry.separation_m = p(2);
  f.sd_left = std::sqrt(cov(0, 0)) / p(0);
  f.sd_right = std::sqrt(cov(1, 1)) / p(1);
  f.sd_separation = std::sqrt(cov(2, 2)) / p(2);
}

/// Gyro: dyaw = S (gyro - bias dt), linear in (S, S bias).
void fitGyroWindows(const std::vector<ReferenceWindow>& ws, ReferenceFit& f) {
  const int n = static_cast<int>(ws.size());
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    const ReferenceWindow& w = ws[static_cast<size_t>(i)];
    A.row(i) << w.gyro, -w.dt;
    y(i) = w.dyaw;
  }
  const Eigen::Vector2d q = A.colPivHouseholderQr().solve(y);
  const double g2 = (A * q - y).squaredNorm() / std::max(1, n - 2);
  f.gyro_scale = q(0);
  f.sd_gyro_scale = std::sqrt(g2 * (A.transpose() * A).inverse()(0, 0)) / q(0);
}

/// Whole-run totals, which no lag or jitter affects. Path length (the reference decimated to 0.2 s steps) over the
/// odometry distance gives the tick scale (both wheels, the nominal ratio kept: one run's net turn cannot separate
/// the wheels); the net heading change over the odometry's gives the separation; over the gyro's angle (bias from
/// the standstills), the gyro scale.
void fitTotals(const std::vector<Session>& runs, const WheelGeometry& g, ReferenceFit& f) {
  f.totals = true;
  double truth_len = 0, truth_turn = 0, odo_len = 0, odo_turn = 0, gyro_turn = 0;
  for (const Session& s : runs) {
    const TruthPose* last = &s.truth.front();
    for (const auto& tp : s.truth) {
      if (tp.time_us - last->time_us < 200000) continue;
      truth_len += std::hypot(tp.x_m - last->x_m, tp.y_m - last->y_m);
      last = &tp;
    }
    truth_len += std::hypot(s.truth.back().x_m - last->x_m, s.truth.back().y_m - last->y_m);
    truth_turn += s.truth.back().yaw_rad - s.truth.front().yaw_rad;
    const Replay odo = replayWheels(s, g);
    odo_len += std::abs(odo.distance_m);
    odo_turn += odo.yaw_rad;
    addBiasCorrectedAngle(s, standstillBias(s, 1.0), gyro_turn);
  }
  const double k = truth_len / odo_len;
  f.geometry = applyScale(g, k);
  f.geometry.separation_m = g.separation_m * k * odo_turn / truth_turn;
  f.gyro_scale = truth_turn / gyro_turn;
  f.sd_left = f.sd_right = kNaN;
  f.sd_separation = f.sd_gyro_scale = kNaN;
}

}  // namespace

ReferenceFit fitReferenceWindows(const std::vector<Session>& runs, const std::vector<RunWindows>& per_run,
                                 const WheelGeometry& g) {
  ReferenceFit f;
  std::vector<ReferenceWindow> ws;
  for (const RunWindows& r : per_run) {
    ws.insert(ws.end(), r.windows.begin(), r.windows.end());
    f.distance_m += r.distance_m;
    f.turned_deg += rad2deg(r.turned_rad);
  }
  fitWheelWindows(ws, g, f);
  fitGyroWindows(ws, f);
  f.windows = static_cast<int>(ws.size());
  if (f.sd_separation <= kMaxWindowedSd && f.sd_gyro_scale <= kMaxWindowedSd) return f;
  // The increments do not determine the parameters (noisy or badly synchronised reference): the totals instead.
  fitTotals(runs, g, f);
  return f;
}

ErrorRow sessionErrors(const Session& s, const WheelGeometry& g, const GyroCalibration& cal, bool assume_closed) {
  ErrorRow row;
  row.log = baseName(s.path);
  const Reference ref = referenceEnd(s, assume_closed);
  row.kind = isClosed(s, assume_closed) ? "closed" : s.path_kind == "straight" ? "straight" : "open";
  const double L = ref.length_m > 0 ? ref.length_m : std::abs(replayWheels(s, g).distance_m);
  auto err = [&](const Replay& e, double& pct, double& deg) {
    pct = ref.known && L > 0 ? 100.0 * std::hypot(e.x_m - ref.x_m, e.y_m - ref.y_m) / L : kNaN;
    deg = ref.known ? rad2deg(wrapAngle(e.yaw_rad - ref.yaw_rad)) : kNaN;
  };
  err(replayWheels(s, g), row.odom_pct, row.odom_heading_deg);
  err(replayGyro(s, g, cal), row.gyro_pct, row.gyro_heading_deg);
  return row;
}

namespace {

/// The length a straight run rolled: GROUND_TRUTH's path length, else the length given (0: unknown).
double rolledLength(const Session& s, double length_m) {
  if (s.truth.size() >= 2) return std::abs(s.truth.back().distance_m - s.truth.front().distance_m);
  return length_m;
}

}  // namespace

double fitRollNoise(const std::vector<Session>& straights, const WheelGeometry& g, double length_m, int& runs) {
  std::vector<double> r2_per_m;
  for (const Session& s : straights) {
    const double L = rolledLength(s, length_m);
    if (!(L > 1.0)) continue;
    const double r = L - std::abs(replayWheels(s, g).distance_m);
    r2_per_m.push_back(r * r / L);
  }
  runs = static_cast<int>(r2_per_m.size());
  if (runs < 3) return kNaN;
  const double n = static_cast<double>(runs);
  return std::sqrt(2.0 * meanOf(r2_per_m) * n / (n - 1.0));
}

double fitScrubFraction(const std::vector<Session>& loops, const WheelGeometry& g, double roll, bool assume_closed) {
  constexpr double kWindowM = 1.0;  // the fused filter's encoder-heading window (core/src/fused.cpp)
  double e2 = 0, var_roll = 0, W = 0;
  int n = 0;
  for (const Session& s : loops) {
    double win_d = 0, win_yaw = 0, travel = 0, yaw = 0, w = 0;
    for (size_t i = 1; i < s.encoders.size(); ++i) {
      const int64_t dl = s.encoders[i].left_count - s.encoders[i - 1].left_count;
      const int64_t dr = s.encoders[i].right_count - s.encoders[i - 1].right_count;
      if (dl == 0 && dr == 0) {
        win_d = win_yaw = 0;  // the filter's window restarts at every stop
        continue;
      }
      const WheelTravel t = wheelTravel(dl, dr, g);
      const BodyIncrement inc = bodyIncrement(t, g.separation_m);
      yaw += inc.dyaw_rad;
      travel += std::abs(t.left_m) + std::abs(t.right_m);
      win_d += inc.ds_m;
      win_yaw += inc.dyaw_rad;
      if (std::abs(win_d) >= kWindowM) {
        w += win_yaw * win_yaw;
        win_d = win_yaw = 0;
      }
    }
    double ref = 0;
    if (s.truth.size() >= 2) {
      ref = s.truth.back().yaw_rad - s.truth.front().yaw_rad;
    } else if (isClosed(s, assume_closed)) {
      ref = 2 * kPi * std::round(yaw / (2 * kPi));
    } else {
      continue;
    }
    e2 += (yaw - ref) * (yaw - ref);
    var_roll += roll * roll * travel / (g.separation_m * g.separation_m);
    W += w;
    ++n;
  }
  if (n < 4 || !(W > 0)) return kNaN;
  const double scrub2 = (e2 * n / (n - 2.0) - var_roll) / W;
  return std::sqrt(std::max(0.0, scrub2));
}

std::vector<FootWindow> footSpeedWindows(const Session& walk, const WheelGeometry& g, const FootConfig& foot) {
  // The fused filter's foot windows (core/src/fused.cpp): 1 s, at least 20 measured frames, 0.2 m rolled.
  constexpr int64_t kWindowUs = 1'000'000;
  constexpr int kMinFrames = 20;
  constexpr double kMinTravelM = 0.2;
  std::vector<FootWindow> out;
  if (walk.mocap.empty()) return out;
  FootReferenced fr(foot);
  CountsAt counts{walk.encoders};
  const double per_l = kPi * g.left_diameter_m / g.counts_per_rev, per_r = kPi * g.right_diameter_m / g.counts_per_rev;
  int64_t t0 = walk.mocap.front().time_us;
  double sum = 0;
  int n = 0;
  for (const MocapFrame& f : walk.mocap) {
    if (f.time_us >= t0 + kWindowUs) {
      double l0, r0, l1, r1;
      if (n >= kMinFrames && counts.at(t0, l0, r0) && counts.at(t0 + kWindowUs, l1, r1)) {
        const double ds = 0.5 * (per_l * (l1 - l0) + per_r * (r1 - r0));
        if (ds >= kMinTravelM) out.push_back({sum / n, ds / (1e-6 * kWindowUs), n});
      }
      t0 += kWindowUs * ((f.time_us - t0) / kWindowUs);
      sum = 0;
      n = 0;
    }
    const FootStep st = fr.update(f);
    if (st.measured && std::isfinite(st.raw_speed_mps)) sum += st.raw_speed_mps, ++n;
  }
  return out;
}

FootSpeedFit fitFootSpeed(const std::vector<Session>& walks, const WheelGeometry& g, const FootConfig& foot) {
  FootSpeedFit out;
  for (const Session& s : walks) {
    const std::vector<FootWindow> ws = footSpeedWindows(s, g, foot);
    if (ws.empty()) continue;
    double fs = 0, es = 0;
    for (const FootWindow& w : ws) fs += w.foot_mps, es += w.encoder_mps;
    const double b = fs / es - 1.0;
    out.bias_per_walk.push_back(b);
    for (const FootWindow& w : ws) out.residuals_mps.push_back(w.foot_mps - (1.0 + b) * w.encoder_mps);
  }
  return out;
}

}  // namespace mocart::tools::calibrate
