#include "mocart/tools/calibrate.hpp"

#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/config_table.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/io/session_log.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include <mocart/session_info_t.hpp>

#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

namespace mocart::tools::calibrate {

namespace {

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

[[noreturn]] void bad(const Session& s, const std::string& why) { throw InputError(s.path + ": " + why); }

double meanOf(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

bool truthClosed(const Session& s) {
  if (s.truth.size() < 2) return false;
  const TruthPose& a = s.truth.front();
  const TruthPose& b = s.truth.back();
  const double gap = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  return gap <= std::max(0.05, 0.01 * std::abs(b.distance_m - a.distance_m));
}

bool isClosed(const Session& s, bool assume) { return s.closed || assume || truthClosed(s); }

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

std::string base(const std::string& p) {
  const auto k = p.find_last_of('/');
  return k == std::string::npos ? p : p.substr(k + 1);
}

}  // namespace

Session readSession(const std::string& path, bool with_mocap) {
  session_log::ReadOptions ro;
  ro.markers = false;
  ro.mocap = with_mocap;
  ro.truth_markers = false;
  ro.inputs = true;
  session_log::SessionLog log = session_log::read(path, ro);
  Session s;
  s.path = path;
  s.encoders = std::move(log.encoders);
  s.gyro = std::move(log.gyro);
  double yaw_prev = 0, yaw_acc = 0;
  for (const sim::TruthSample& t : log.truth) {
    yaw_acc = s.truth.empty() ? t.yaw_rad : yaw_acc + wrapAngle(t.yaw_rad - yaw_prev);
    yaw_prev = t.yaw_rad;
    s.truth.push_back({t.time_us, t.x_m, t.y_m, yaw_acc, t.distance_m});
  }
  if (log.info) {
    s.scenario = log.info->scenario;
    s.path_kind = log.info->path_kind;
    s.direction = log.info->direction;
    s.closed = log.info->closed;
    s.path_length_m = log.info->path_length_m;
  }
  s.mocap = std::move(log.mocap);
  s.skipped = session_log::skippedReport(log);
  if (s.encoders.size() < 2) throw InputError(path + ": no ENCODERS samples: not a mocart session with wheel data");
  auto by_time = [](const auto& a, const auto& b) { return a.time_us < b.time_us; };
  std::stable_sort(s.encoders.begin(), s.encoders.end(), by_time);
  std::stable_sort(s.gyro.begin(), s.gyro.end(), by_time);
  return s;
}

Replay replayWheels(const Session& s, const WheelGeometry& g) {
  Replay out;
  Planar p;
  for (size_t i = 1; i < s.encoders.size(); ++i) {
    const auto& a = s.encoders[i - 1];
    const auto& b = s.encoders[i];
    const BodyIncrement inc =
        bodyIncrement(wheelTravel(b.left_count - a.left_count, b.right_count - a.right_count, g), g.separation_m);
    p = deadReckonStep(p, inc.ds_m, inc.dyaw_rad);
    out.distance_m += inc.ds_m;
    out.turned_rad += std::abs(inc.dyaw_rad);
  }
  out.x_m = p.x_m;
  out.y_m = p.y_m;
  out.yaw_rad = p.yaw_rad;
  return out;
}

Replay replayGyro(const Session& s, const WheelGeometry& g, const GyroCalibration& cal, double min_still_s) {
  GyroOdometry odo(g, GyroBiasConfig{min_still_s}, cal);
  Replay out;
  size_t k = 0;
  CartPose last;
  double prev_yaw = 0;
  for (const EncoderSample& e : s.encoders) {
    while (k < s.gyro.size() && s.gyro[k].time_us <= e.time_us) odo.addGyro(s.gyro[k++]);
    last = odo.update(e);
    out.turned_rad += std::abs(last.yaw_rad - prev_yaw);
    prev_yaw = last.yaw_rad;
  }
  out.x_m = last.x_m;
  out.y_m = last.y_m;
  out.yaw_rad = last.yaw_rad;
  out.distance_m = last.distance_m;
  return out;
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

LoopFit fitLoops(const std::vector<Session>& loops, const WheelGeometry& g, bool assume_closed) {
  if (loops.empty()) throw InputError("loops: no sessions given");
  std::vector<Reference> refs;
  for (const Session& s : loops) {
    const Replay r = replayWheels(s, g);
    if (std::abs(r.distance_m) < 1.0) bad(s, "the cart does not move (< 1 m): not a loop");
    if (!isClosed(s, assume_closed))
      bad(s, "not a closed path (SESSION_INFO and GROUND_TRUTH say the end is not the start; --closed forces it)");
    if (std::abs(r.yaw_rad) < deg2rad(270.0))
      bad(s, "turns only " + fmt("%.0f", rad2deg(r.yaw_rad)) +
                 " deg: a loop must turn 360 deg (a straight or "
                 "shuttle run cannot calibrate the wheel ratio)");
    refs.push_back(referenceEnd(s, assume_closed));
  }
  auto residuals = [&](const Eigen::Vector2d& p) {
    const WheelGeometry gg = applyRatio(g, std::exp(p(0)), std::exp(p(1)));
    Eigen::VectorXd r(2 * loops.size());
    for (size_t i = 0; i < loops.size(); ++i) {
      const Replay e = replayWheels(loops[i], gg);
      r(2 * i) = e.x_m - refs[i].x_m;
      r(2 * i + 1) = e.y_m - refs[i].y_m;
    }
    return r;
  };
  LoopFit f;
  f.loops = static_cast<int>(loops.size());
  Eigen::Vector2d p(0, 0);
  Eigen::VectorXd r = residuals(p);
  f.rms_before_m = std::sqrt(r.squaredNorm() / static_cast<double>(loops.size()));
  for (int it = 0; it < 12; ++it) {
    Eigen::MatrixXd J(r.size(), 2);
    const double h = 1e-6;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d dp = p;
      dp(k) += h;
      J.col(k) = (residuals(dp) - r) / h;
    }
    const Eigen::Vector2d step = J.colPivHouseholderQr().solve(-r);
    p += step;
    r = residuals(p);
    if (step.norm() < 1e-9) break;
  }
  f.ratio = std::exp(p(0));
  f.wheelbase = std::exp(p(1));
  f.rms_after_m = std::sqrt(r.squaredNorm() / static_cast<double>(loops.size()));
  if (loops.size() >= 3) {
    // 1 sigma of log E_d (a relative s.d.) from the residuals: sigma^2 (J^T J)^-1, 2n residuals, 2 parameters.
    Eigen::MatrixXd J(r.size(), 2);
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d dp = p;
      dp(k) += 1e-6;
      J.col(k) = (residuals(dp) - r) / 1e-6;
    }
    const double s2 = r.squaredNorm() / static_cast<double>(r.size() - 2);
    const Eigen::Matrix2d cov = s2 * (J.transpose() * J).inverse();
    f.ratio_sd = std::sqrt(std::max(0.0, cov(0, 0)));
    f.wheelbase_sd = std::sqrt(std::max(0.0, cov(1, 1)));
  }

  // UMBmark's closed form when every loop is an L x L square (scenario square_<L>m_cw/ccw) in both directions.
  std::vector<double> xcw, xccw;
  double side = 0;
  bool squares = true;
  for (size_t i = 0; i < loops.size() && squares; ++i) {
    const std::string& n = loops[i].scenario;
    double L = 0;
    if (n.rfind("square_", 0) != 0 || std::sscanf(n.c_str(), "square_%lfm", &L) != 1 || (side > 0 && L != side)) {
      squares = false;
      break;
    }
    side = L;
    const Replay e = replayWheels(loops[i], g);
    (loops[i].direction > 0 ? xcw : xccw).push_back(refs[i].x_m - e.x_m);
  }
  if (squares && !xcw.empty() && !xccw.empty()) {
    f.umbmark = true;
    std::tie(f.umb_ratio, f.umb_wheelbase) = umbmark(meanOf(xcw), meanOf(xccw), side, g.separation_m);
  }
  return f;
}

double fitDistanceScale(const std::vector<Session>& straights, const WheelGeometry& g, double length_m,
                        std::vector<double>* per_run) {
  if (straights.empty()) throw InputError("straight: no sessions given");
  std::vector<double> k;
  for (const Session& s : straights) {
    const Replay r = replayWheels(s, g);
    if (std::abs(r.distance_m) < 1.0) bad(s, "the cart does not move (< 1 m): no distance to calibrate");
    if (std::abs(r.yaw_rad) > deg2rad(20.0) || r.turned_rad > deg2rad(45.0))
      bad(s, "turns " + fmt("%.0f", rad2deg(r.yaw_rad)) + " deg: not a straight run");
    double truth = length_m;
    if (!(truth > 0)) {
      if (s.truth.size() < 2) bad(s, "no GROUND_TRUTH and no --length: the run's true length is unknown");
      const TruthPose& a = s.truth.front();
      const TruthPose& b = s.truth.back();
      truth = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    }
    k.push_back(truth / std::abs(r.distance_m));
  }
  if (per_run) *per_run = k;
  return meanOf(k);
}

WheelGeometry applyScale(const WheelGeometry& g, double scale) {
  WheelGeometry o = g;
  o.left_diameter_m *= scale;
  o.right_diameter_m *= scale;
  o.separation_m *= scale;  // keeps the heading per tick: the loops fixed D/b, the straight run fixes D
  return o;
}

TurnFit fitGyroScale(const std::vector<Session>& runs, bool assume_closed) {
  if (runs.empty()) throw InputError("turns: no sessions given");
  TurnFit f;
  for (const Session& s : runs) {
    const BiasModel bias = standstillBias(s, 1.0);
    if (!bias.ok) bad(s, "no standstill of 1 s at the start or end: the gyro bias is unknown");
    double angle = 0;
    for (const GyroSample& g : s.gyro)
      if (usable(g)) angle += (rateOf(g) - bias.at(g.time_us)) * g.dt_s;
    double ref = 0;
    int n = 0;
    if (s.truth.size() >= 2) {
      ref = s.truth.back().yaw_rad - s.truth.front().yaw_rad;
    } else if (isClosed(s, assume_closed)) {
      n = static_cast<int>(std::lround(std::abs(angle) / (2 * kPi)));
      ref = (angle < 0 ? -1.0 : 1.0) * 2 * kPi * n;
    } else {
      bad(s, "neither GROUND_TRUTH nor a closed path: the angle turned is unknown");
    }
    if (std::abs(ref) < kPi) bad(s, "turns " + fmt("%.0f", rad2deg(ref)) + " deg: too little to fit a gyro scale");
    f.per_run.push_back(ref / angle);
    f.turns.push_back(n);
  }
  f.scale_factor = meanOf(f.per_run);
  return f;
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

AllanFit allanFromStandstill(const Session& s) {
  // The longest interval with no encoder motion.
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
  std::vector<double> rate, dts;
  for (const GyroSample& g : s.gyro) {
    if (g.time_us <= e[best_a].time_us || g.time_us > e[best_b].time_us || !usable(g)) continue;
    rate.push_back(rateOf(g));
    dts.push_back(g.dt_s);
  }
  const double dur = std::accumulate(dts.begin(), dts.end(), 0.0);
  if (dur < 100.0)
    bad(s, "the longest standstill with gyro data lasts " + fmt("%.1f", dur) +
               " s: the Allan deviation needs at least 100 s still (e.g. scenario still_600s)");
  std::vector<double> sorted = dts;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double tau0 = sorted[sorted.size() / 2];
  AllanFit f = fitAllan(allanDeviation(rate, tau0, octaveFactors(static_cast<int64_t>(rate.size()))));
  f.mean_rate_radps = meanOf(rate);
  f.duration_s = dur;
  return f;
}

std::string allanCsv(const AllanFit& f) {
  std::ostringstream o;
  o << "tau_s,adev_radps,m,arw_line_radps,rrw_line_radps\n";
  for (const AllanPoint& p : f.points) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.6g,%.9g,%lld,%.9g,%.9g\n", p.tau_s, p.adev, static_cast<long long>(p.m),
                  f.arw_rad_per_sqrt_s / std::sqrt(p.tau_s), f.rrw_radps_per_sqrt_s * std::sqrt(p.tau_s / 3.0));
    o << buf;
  }
  return o.str();
}

void allanPlot(const AllanFit& f, const std::string& png_path) {
  if (f.points.empty()) throw std::runtime_error("no Allan deviation points to plot");
  const int W = 820, H = 600, L = 90, R = 30, T = 40, B = 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double lx0 = std::floor(std::log10(f.points.front().tau_s)), lx1 = std::ceil(std::log10(f.points.back().tau_s));
  double ly0 = 1e9, ly1 = -1e9;
  for (const auto& p : f.points) ly0 = std::min(ly0, std::log10(p.adev)), ly1 = std::max(ly1, std::log10(p.adev));
  ly0 = std::floor(ly0 - 0.2);
  ly1 = std::ceil(ly1 + 0.2);
  if (lx1 <= lx0) lx1 = lx0 + 1;
  auto px = [&](double tau, double s) {
    return cv::Point(L + static_cast<int>((std::log10(tau) - lx0) / (lx1 - lx0) * (W - L - R)),
                     T + static_cast<int>((ly1 - std::log10(s)) / (ly1 - ly0) * (H - T - B)));
  };
  const cv::Scalar black(0, 0, 0), grey(210, 210, 210), blue(200, 80, 0), red(0, 0, 220), green(0, 150, 0);
  for (double d = lx0; d <= lx1 + 1e-9; d += 1) {
    cv::line(img, px(std::pow(10, d), std::pow(10, ly0)), px(std::pow(10, d), std::pow(10, ly1)), grey, 1);
    cv::putText(img, "1e" + std::to_string(static_cast<int>(d)),
                px(std::pow(10, d), std::pow(10, ly0)) + cv::Point(-15, 20), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
                cv::LINE_AA);
  }
  for (double d = ly0; d <= ly1 + 1e-9; d += 1) {
    cv::line(img, px(std::pow(10, lx0), std::pow(10, d)), px(std::pow(10, lx1), std::pow(10, d)), grey, 1);
    cv::putText(img, "1e" + std::to_string(static_cast<int>(d)),
                px(std::pow(10, lx0), std::pow(10, d)) + cv::Point(-45, 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, {L, T}, {W - R, H - B}, black, 1);
  auto curve = [&](auto fn, const cv::Scalar& c) {
    std::vector<cv::Point> pts;
    for (int i = 0; i <= 100; ++i) {
      const double lt = lx0 + (lx1 - lx0) * i / 100.0;
      const double v = fn(std::pow(10, lt));
      if (v > 0 && std::log10(v) >= ly0 && std::log10(v) <= ly1) pts.push_back(px(std::pow(10, lt), v));
    }
    if (pts.size() >= 2) cv::polylines(img, pts, false, c, 1, cv::LINE_AA);
  };
  if (f.arw_rad_per_sqrt_s > 0) curve([&](double t) { return f.arw_rad_per_sqrt_s / std::sqrt(t); }, blue);
  if (f.rrw_radps_per_sqrt_s > 0) curve([&](double t) { return f.rrw_radps_per_sqrt_s * std::sqrt(t / 3.0); }, red);
  curve([&](double) { return 0.664 * f.bias_instability_radps; }, green);
  std::vector<cv::Point> pts;
  for (const auto& p : f.points) pts.push_back(px(p.tau_s, p.adev));
  cv::polylines(img, pts, false, black, 2, cv::LINE_AA);
  for (const auto& p : pts) cv::circle(img, p, 3, black, -1, cv::LINE_AA);
  auto label = [&](const std::string& t, int row, const cv::Scalar& c) {
    cv::putText(img, t, {L + 10, T + 20 + 18 * row}, cv::FONT_HERSHEY_SIMPLEX, 0.45, c, 1, cv::LINE_AA);
  };
  label("gyro Allan deviation (overlapping), rad/s vs tau, s; " + fmt("%.0f", f.duration_s) + " s still", 0, black);
  label("ARW N = " + fmt("%.3g", f.arw_rad_per_sqrt_s) + " rad/sqrt(s) (-1/2 line at 1 s)", 1, blue);
  label("bias instability B = " + fmt("%.3g", f.bias_instability_radps) + " rad/s (min / 0.664 at " +
            fmt("%.3g", f.tau_min_s) + " s)",
        2, green);
  label("RRW K = " + fmt("%.3g", f.rrw_radps_per_sqrt_s) + " rad/s/sqrt(s) (+1/2 line at 3 s)", 3, red);
  cv::putText(img, "tau, s", {W / 2 - 20, H - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
  if (!cv::imwrite(png_path, img)) throw std::runtime_error("cannot write " + png_path);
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

constexpr double kMaxWindowedSd = 0.02;  // the windowed fit is used when its separation and gyro scale are this good

ReferenceFit fitReference(const std::vector<Session>& runs_in, const WheelGeometry& g, double window_s) {
  if (runs_in.empty()) throw InputError("reference: no sessions given");
  // The reference's clock against the robot's: the lag that best lines up its heading increments with the gyro's.
  std::vector<Session> runs = runs_in;
  double lag_sum = 0;
  for (Session& s : runs) {
    const double lag = referenceLag(s);
    lag_sum += lag;
    for (auto& p : s.truth) p.time_us -= static_cast<int64_t>(std::llround(lag * 1e6));
  }
  // Window increments: counts (nL, nR), truth forward distance and heading change, gyro angle and its span.
  struct W {
    double nl, nr, ds, dyaw, gyro, dt;
  };
  std::vector<W> ws;
  ReferenceFit f;
  const int64_t win = static_cast<int64_t>(window_s * 1e6);
  for (const Session& s : runs) {
    if (s.truth.size() < 10) bad(s, "no GROUND_TRUTH: nothing to calibrate against");
    CountsAt counts{s.encoders};
    double l0 = 0, r0 = 0, l1 = 0, r1 = 0;
    size_t a = 0, k = 0;
    double dist = 0, turn = 0;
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
        W w{l1 - l0, r1 - r0, ds, Bp.yaw_rad - A.yaw_rad, 0.0, 0.0};
        while (k < s.gyro.size() && s.gyro[k].time_us <= A.time_us) ++k;
        for (size_t j = k; j < s.gyro.size() && s.gyro[j].time_us <= Bp.time_us; ++j) {
          if (!usable(s.gyro[j])) continue;
          w.gyro += rateOf(s.gyro[j]) * s.gyro[j].dt_s;
          w.dt += s.gyro[j].dt_s;
        }
        ws.push_back(w);
        dist += std::abs(ds);
        turn += std::abs(w.dyaw);
      }
      a = b;
    }
    if (dist < 1.0) bad(s, "the reference shows less than 1 m of motion: nothing to calibrate");
    if (turn < deg2rad(90)) bad(s, "the reference turns less than 90 deg: the wheelbase cannot be fitted");
    f.distance_m += dist;
    f.turned_deg += rad2deg(turn);
  }
  // Gauss-Newton on (cL, cR, b): m per tick of each wheel and the separation; heading residuals weighted by b0/2
  // (a heading error as the wheel travel it takes).
  const double cl0 = kPi * g.left_diameter_m / g.counts_per_rev, cr0 = kPi * g.right_diameter_m / g.counts_per_rev;
  Eigen::Vector3d p(cl0, cr0, g.separation_m);
  const double wy = 0.5 * g.separation_m;
  const int n = static_cast<int>(ws.size());
  Eigen::VectorXd r(2 * n);
  Eigen::MatrixXd J(2 * n, 3);
  for (int it = 0; it < 20; ++it) {
    for (int i = 0; i < n; ++i) {
      const W& w = ws[static_cast<size_t>(i)];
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
  // Gyro: dyaw = S (gyro - bias dt), linear in (S, S bias).
  Eigen::MatrixXd A(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    const W& w = ws[static_cast<size_t>(i)];
    A.row(i) << w.gyro, -w.dt;
    y(i) = w.dyaw;
  }
  const Eigen::Vector2d q = A.colPivHouseholderQr().solve(y);
  const double g2 = (A * q - y).squaredNorm() / std::max(1, n - 2);
  f.gyro_scale = q(0);
  f.sd_gyro_scale = std::sqrt(g2 * (A.transpose() * A).inverse()(0, 0)) / q(0);
  f.windows = n;
  f.lag_s = lag_sum / static_cast<double>(runs.size());
  if (f.sd_separation <= kMaxWindowedSd && f.sd_gyro_scale <= kMaxWindowedSd) return f;
  // The increments do not determine the parameters (noisy or badly synchronised reference): whole-run totals
  // instead, which no lag or jitter affects. Path length (the reference decimated to 0.2 s steps) over the odometry
  // distance gives the tick scale (both wheels, the nominal ratio kept: one run's net turn cannot separate the
  // wheels); the net heading change over the odometry's gives the separation; over the gyro's angle (bias from the
  // standstills), the gyro scale.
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
    const BiasModel bias = standstillBias(s, 1.0);
    for (const GyroSample& gs : s.gyro)
      if (usable(gs)) gyro_turn += (rateOf(gs) - bias.at(gs.time_us)) * gs.dt_s;
  }
  const double k = truth_len / odo_len;
  f.geometry = applyScale(g, k);
  f.geometry.separation_m = g.separation_m * k * odo_turn / truth_turn;
  f.gyro_scale = truth_turn / gyro_turn;
  f.sd_left = f.sd_right = kNaN;
  f.sd_separation = f.sd_gyro_scale = kNaN;
  return f;
}

ErrorRow sessionErrors(const Session& s, const WheelGeometry& g, const GyroCalibration& cal, bool assume_closed) {
  ErrorRow row;
  row.log = base(s.path);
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

double sampleSd(const std::vector<double>& v) {
  if (v.size() < 2) return kNaN;
  const double m = meanOf(v);
  double s2 = 0;
  for (double x : v) s2 += (x - m) * (x - m);
  return std::sqrt(s2 / static_cast<double>(v.size() - 1));
}

/// The length a straight run rolled: GROUND_TRUTH's path length, else the length given (0: unknown).
double rolledLength(const Session& s, double length_m) {
  if (s.truth.size() >= 2) return std::abs(s.truth.back().distance_m - s.truth.front().distance_m);
  return length_m;
}

/// roll^2 from the straights' distance residuals (NoiseFit); NaN with fewer than 3 runs of known length.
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

/// scrub_fraction from the loops' wheel-odometry heading residuals (NoiseFit); NaN with fewer than 4 loops.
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

}  // namespace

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

namespace {

/// The fused filter's figures from the sessions the geometry was fitted on (NoiseFit).
NoiseFit fitNoise(const Result& res, const std::vector<Session>& straights, const std::vector<Session>& loops,
                  const std::vector<double>& scale_per_run, const Request& req, const FootConfig& foot) {
  NoiseFit nf;
  nf.fused = res.nominal_fused;
  FusedConfig& f = nf.fused;
  auto& L = nf.lines;
  const double roll = fitRollNoise(straights, res.geometry, req.straight_length_m, nf.roll_runs);
  if (std::isfinite(roll)) {
    nf.roll = true;
    f.roll_noise_m_per_sqrt_m = roll;
    L.push_back("noise: rolling " + fmt("%.3g", roll) + " m/sqrt(m) per wheel from " + std::to_string(nf.roll_runs) +
                " straight runs' distance residuals");
  } else if (!straights.empty()) {
    L.push_back("noise: rolling not fitted (needs 3 straight runs of known length; " + std::to_string(nf.roll_runs) +
                " given): kept " + fmt("%.3g", f.roll_noise_m_per_sqrt_m));
  }
  if (!loops.empty()) {
    const double scrub = fitScrubFraction(loops, res.geometry, f.roll_noise_m_per_sqrt_m, req.assume_closed);
    if (std::isfinite(scrub)) {
      nf.scrub = true;
      nf.scrub_loops = static_cast<int>(loops.size());
      f.scrub_fraction = std::max(scrub, 0.002);
      L.push_back("noise: scrubbing " + fmt("%.4f", f.scrub_fraction) + " of the angle turned from " +
                  std::to_string(loops.size()) + " loops' wheel-odometry heading residuals" +
                  (scrub < 0.002 ? " (the residuals are all rolling noise: floor 0.002)" : ""));
    } else {
      L.push_back("noise: scrubbing not fitted (needs 4 loops): kept " + fmt("%.4f", f.scrub_fraction));
    }
  }
  // The foot speed's scale error per walk (its windows' foot / encoder speed - 1), and the noise about it.
  std::vector<double> bias_per_walk, foot_res;
  for (const Session& s : straights) {
    const std::vector<FootWindow> ws = footSpeedWindows(s, res.geometry, foot);
    if (ws.empty()) continue;
    double fs = 0, es = 0;
    for (const FootWindow& w : ws) fs += w.foot_mps, es += w.encoder_mps;
    const double b = fs / es - 1.0;
    bias_per_walk.push_back(b);
    for (const FootWindow& w : ws) foot_res.push_back(w.foot_mps - (1.0 + b) * w.encoder_mps);
  }
  if (foot_res.size() >= 10) {
    nf.foot = true;
    nf.foot_windows = static_cast<int>(foot_res.size());
    double s2 = 0;
    for (double r : foot_res) s2 += r * r;
    f.foot_speed_noise_mps = std::sqrt(s2 / static_cast<double>(foot_res.size()));
    f.foot_speed_bias = meanOf(bias_per_walk);
    // One walk's scatter of the bias (conservative), a floor of 0.2 %; with one walk, the default's s.d. stays.
    const double sd = sampleSd(bias_per_walk);
    if (std::isfinite(sd)) f.foot_speed_bias_sd = std::max(sd, 0.002);
    L.push_back("noise: foot speed " + fmt("%.4f", f.foot_speed_noise_mps) + " m/s about its scale error " +
                fmt("%+.4f", f.foot_speed_bias) + " (s.d. " + fmt("%.4f", f.foot_speed_bias_sd) + ", heel slip) from " +
                std::to_string(foot_res.size()) + " 1 s windows of " + std::to_string(bias_per_walk.size()) +
                " walks against the calibrated encoders");
  } else if (!straights.empty()) {
    L.push_back("noise: foot speed not fitted (" + std::to_string(foot_res.size()) +
                " 1 s windows with a planted foot in the straights; 10 needed): kept " +
                fmt("%.3f", f.foot_speed_noise_mps));
  }
  // The prior s.d. of what was fitted: one run's scatter (conservative), or the fit's own 1 sigma; with a floor.
  auto prior = [&](const char* what, double& sd, double v, double floor) {
    if (!std::isfinite(v)) return;
    sd = std::max(v, floor);
    L.push_back(std::string("noise: ") + what + " prior s.d. " + fmt("%.4f", sd));
  };
  if (res.has_scale)
    prior("wheel scale (per-run spread of the straights)", f.wheel_scale_sd, sampleSd(scale_per_run), 0.001);
  if (res.has_turns)
    prior("gyro scale (per-run spread of the turns)", f.gyro_scale_sd, sampleSd(res.turns.per_run), 0.0005);
  if (res.has_loops) {
    prior("diameter ratio (the loop fit's 1 sigma)", f.diameter_ratio_sd, res.loops.ratio_sd, 0.0005);
    prior("separation (the loop fit's 1 sigma)", f.separation_sd, res.loops.wheelbase_sd, 0.0005);
  }
  if (res.has_reference) {
    const ReferenceFit& r = res.reference;
    // The totals fit: the path length of a noisy reference is good to about 1 %, the net turn to about 0.5 %.
    const double ws = r.totals ? 0.01 : std::max(r.sd_left, r.sd_right);
    const double gs = r.totals ? 0.005 : r.sd_gyro_scale;
    if (!res.has_scale) prior("wheel scale (the reference fit's 1 sigma)", f.wheel_scale_sd, ws, 0.001);
    if (!res.has_turns) prior("gyro scale (the reference fit's 1 sigma)", f.gyro_scale_sd, gs, 0.0005);
  }
  return nf;
}

}  // namespace

Result run(const Request& req) {
  Result res;
  FootConfig foot;
  if (!req.base.empty()) {
    const SessionConfig c = loadSessionConfig(req.base);
    res.nominal = c.estimator.wheels;
    res.nominal_gyro = c.estimator.gyro;
    res.nominal_fused = c.estimator.fused;
    foot = c.estimator.foot;
  }
  res.geometry = res.nominal;
  res.gyro = res.nominal_gyro;
  std::map<std::string, Session> cache;
  // Progress: the distinct sessions read, the fits, the sessions of the before/after table.
  int steps_done = 0, steps_total = 0;
  {
    std::set<std::string> all, moving;
    for (const auto* list : {&req.reference, &req.loops, &req.straights, &req.turns, &req.still}) {
      for (const auto& p : *list) {
        all.insert(p);
        if (list != &req.still) moving.insert(p);
      }
    }
    for (const auto* list : {&req.reference, &req.loops, &req.straights, &req.turns, &req.still})
      steps_total += list->empty() ? 0 : 1;
    steps_total += static_cast<int>(all.size() + moving.size());
  }
  auto step = [&] {
    ++steps_done;
    if (req.on_progress) req.on_progress(steps_done, steps_total);
  };
  auto load = [&](const std::vector<std::string>& paths, bool with_mocap = false) {
    std::vector<Session> out;
    for (const auto& p : paths) {
      auto it = cache.find(p);
      if (it != cache.end() && with_mocap && it->second.mocap.empty()) {
        it->second = readSession(p, true);  // read before without its frames
      } else if (it == cache.end()) {
        it = cache.emplace(p, readSession(p, with_mocap)).first;
        step();
        std::istringstream skipped(it->second.skipped);  // one line each (the session file quotes them as comments)
        for (std::string l; std::getline(skipped, l);) res.lines.push_back("skipped in " + base(p) + ": " + l);
      }
      out.push_back(it->second);
    }
    return out;
  };
  auto names = [](const std::vector<std::string>& v) {
    std::string o;
    for (const auto& p : v) o += (o.empty() ? "" : " ") + base(p);
    return o;
  };
  auto& L = res.lines;
  std::vector<double> scale_per_run;
  if (!req.reference.empty()) {
    res.reference = fitReference(load(req.reference), res.geometry);
    step();
    res.has_reference = true;
    res.geometry = res.reference.geometry;
    res.gyro.scale_factor = res.reference.gyro_scale;
    const auto& f = res.reference;
    L.push_back("reference (GROUND_TRUTH increments, " + std::to_string(f.windows) + " windows of 0.5 s, " +
                fmt("%.2f", f.distance_m) + " m, " + fmt("%.0f", f.turned_deg) + " deg turned, reference lag " +
                fmt("%+.2f", f.lag_s) + " s): " + names(req.reference));
    if (f.totals)
      L.push_back(
          "  the 0.5 s increments do not determine the fit (1 sigma > 2 %): whole-run totals used (path length, "
          "net heading change; nominal wheel ratio kept)");
    auto sd = [&](double v) { return std::isfinite(v) ? " (+-" + fmt("%.2g", 100 * v) + " %)" : std::string(); };
    L.push_back("  tick scale left " + fmt("%.5f", res.geometry.left_diameter_m / res.nominal.left_diameter_m) +
                sd(f.sd_left) + ", right " + fmt("%.5f", res.geometry.right_diameter_m / res.nominal.right_diameter_m) +
                sd(f.sd_right) + ", separation " + fmt("%.5f", res.geometry.separation_m / res.nominal.separation_m) +
                sd(f.sd_separation) + ", gyro scale " + fmt("%.5f", f.gyro_scale) + sd(f.sd_gyro_scale) +
                (f.totals ? "" : "; 1 sigma from the residuals"));
  }
  if (!req.loops.empty()) {
    res.loops = fitLoops(load(req.loops), res.geometry, req.assume_closed);
    step();
    res.has_loops = true;
    res.geometry = applyRatio(res.geometry, res.loops.ratio, res.loops.wheelbase);
    L.push_back("loops (least-squares closure of " + std::to_string(res.loops.loops) +
                " loops, mean diameter kept): " + names(req.loops));
    L.push_back("  E_d = D_R/D_L = " + fmt("%.6f", res.loops.ratio) + ", E_b = " + fmt("%.6f", res.loops.wheelbase) +
                "; end residual RMS " + fmt("%.3f", res.loops.rms_before_m) + " m -> " +
                fmt("%.3f", res.loops.rms_after_m) + " m");
    if (res.loops.umbmark)
      L.push_back("  UMBmark closed form (cross-check, not used): E_d = " + fmt("%.6f", res.loops.umb_ratio) +
                  ", E_b = " + fmt("%.6f", res.loops.umb_wheelbase));
  }
  if (!req.straights.empty()) {
    res.scale = fitDistanceScale(load(req.straights, true), res.geometry, req.straight_length_m, &scale_per_run);
    step();
    res.has_scale = true;
    res.geometry = applyScale(res.geometry, res.scale);
    L.push_back("distance scale " + fmt("%.6f", res.scale) + " (" +
                (req.straight_length_m > 0 ? fmt("%.3f m given", req.straight_length_m) : std::string("GROUND_TRUTH")) +
                "; diameters and separation scaled): " + names(req.straights));
  }
  if (!req.turns.empty()) {
    res.turns = fitGyroScale(load(req.turns), req.assume_closed);
    step();
    res.has_turns = true;
    res.gyro.scale_factor = res.turns.scale_factor;
    L.push_back("gyro scale " + fmt("%.6f", res.turns.scale_factor) + " (bias-corrected angle vs 360 deg x n or " +
                "GROUND_TRUTH, mean of " + std::to_string(res.turns.per_run.size()) + " runs): " + names(req.turns));
  }
  if (req.still.size() > 1) throw ConfigError("command line", "--still", "one standstill session, not several");
  if (!req.still.empty()) {
    auto still = load(req.still);
    res.allan = allanFromStandstill(still.front());
    step();
    res.has_allan = true;
    res.gyro.arw_rad_per_sqrt_s = res.allan.arw_rad_per_sqrt_s;
    if (res.allan.rrw_radps_per_sqrt_s > 0) res.gyro.rate_random_walk_radps_per_sqrt_s = res.allan.rrw_radps_per_sqrt_s;
    L.push_back("standstill " + fmt("%.0f", res.allan.duration_s) + " s (Allan deviation): ARW " +
                fmt("%.4g", res.allan.arw_rad_per_sqrt_s) + " rad/sqrt(s), bias instability " +
                fmt("%.4g", res.allan.bias_instability_radps) + " rad/s at " + fmt("%.3g", res.allan.tau_min_s) +
                " s, RRW " + fmt("%.4g", res.allan.rrw_radps_per_sqrt_s) + " rad/s/sqrt(s), bias " +
                fmt("%.4g", res.allan.mean_rate_radps) + " rad/s: " + names(req.still));
    if (!req.allan_csv.empty()) {
      std::ofstream o(req.allan_csv);
      o << allanCsv(res.allan);
      if (!o.flush()) throw std::runtime_error("cannot write " + req.allan_csv);
    }
    if (!req.allan_png.empty()) allanPlot(res.allan, req.allan_png);
  }
  if (!L.empty()) {
    // The fused filter's figures from the same sessions, with the calibrated geometry.
    const std::vector<Session> none;
    res.noise = fitNoise(res, req.straights.empty() ? none : load(req.straights, true),
                         req.loops.empty() ? none : load(req.loops), scale_per_run, req, foot);
    L.insert(L.end(), res.noise.lines.begin(), res.noise.lines.end());
  }
  if (L.empty())
    throw ConfigError("command line", "modes",
                      "nothing to calibrate: give --loop, --straight, --turns, "
                      "--still or --reference sessions");
  // Before/after: every session with motion, nominal vs calibrated.
  std::ostringstream t;
  t << "| session | kind | odom nominal | odom calibrated | gyro nominal | gyro calibrated "
       "|\n|---|---|---|---|---|---|\n";
  std::set<std::string> seen;
  for (const auto* list : {&req.reference, &req.loops, &req.straights, &req.turns}) {
    for (const auto& p : *list) {
      if (!seen.insert(p).second) continue;
      const Session& s = cache.at(p);
      const ErrorRow a = sessionErrors(s, res.nominal, res.nominal_gyro, req.assume_closed);
      const ErrorRow b = sessionErrors(s, res.geometry, res.gyro, req.assume_closed);
      auto cell = [](double pct, double deg) {
        return std::isfinite(pct) ? fmt("%.3f %%", pct) + " / " + fmt("%+.2f deg", deg) : std::string("n/a");
      };
      t << "| " << a.log << " | " << a.kind << " | " << cell(a.odom_pct, a.odom_heading_deg) << " | "
        << cell(b.odom_pct, b.odom_heading_deg) << " | " << cell(a.gyro_pct, a.gyro_heading_deg) << " | "
        << cell(b.gyro_pct, b.gyro_heading_deg) << " |\n";
      step();
    }
  }
  res.table = t.str();
  return res;
}

std::string sessionYaml(const Result& r, const std::string& base_text) {
  SessionConfig fit;
  fit.estimator.wheels = r.geometry;
  fit.estimator.gyro = r.gyro;
  fit.estimator.fused = r.noise.fused;
  // The fit's cart: and gyro: first, then the base file's other sections in its order, its estimator's fused: keys
  // replaced by the fitted ones.
  YAML::Node root(YAML::NodeType::Map);
  config::setSection(root, "cart", fit);
  config::setSection(root, "gyro", fit);
  const YAML::Node base = YAML::Load(base_text);
  if (base.IsMap()) {
    for (const auto& kv : base) {
      const std::string k = kv.first.Scalar();
      if (k != "cart" && k != "gyro") root[k] = kv.second;
    }
  }
  config::setSection(root, "estimator.fused", fit);
  std::vector<std::string> comments{"Calibrated by mocart-calibrate (docs/tools.md) from:"};
  for (const auto& l : r.lines) comments.push_back("  " + l);
  comments.push_back("cart, gyro and estimator.fused are the fit's" +
                     std::string(base.IsMap() ? "; the other keys are the base session file's" : ""));
  return config::emit(root, comments);
}

}  // namespace mocart::tools::calibrate
