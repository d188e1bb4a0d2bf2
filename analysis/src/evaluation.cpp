#include "mocart/analysis/evaluation.hpp"

#include "mocart/core/geometry.hpp"
#include "mocart/core/loop_closure.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace mocart::eval {

std::vector<std::pair<size_t, size_t>> associate(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                                 int64_t max_diff_us) {
  std::vector<std::pair<size_t, size_t>> out;
  if (a.empty() || b.empty()) return out;
  const bool b_drives = b.size() <= a.size();
  const std::vector<int64_t>& s = b_drives ? b : a;  // driving (shorter)
  const std::vector<int64_t>& l = b_drives ? a : b;
  for (size_t i = 0; i < s.size(); ++i) {
    const int64_t t = s[i];
    if (t < l.front() - max_diff_us || t > l.back() + max_diff_us) continue;
    size_t j = static_cast<size_t>(std::upper_bound(l.begin(), l.end(), t) - l.begin());
    if (j >= l.size()) j = l.size() - 1;
    const int64_t ub = l[j] - t;
    const int64_t lb = j > 0 ? t - l[j - 1] : INT64_MAX;
    size_t best;
    if (ub <= max_diff_us && ub < lb) {
      best = j;
    } else if (lb <= max_diff_us && lb <= ub) {
      best = j - 1;
    } else {
      continue;
    }
    out.emplace_back(b_drives ? best : i, b_drives ? i : best);
  }
  return out;
}

double referenceTimingSd(const std::vector<TruthPoint>& truth) {
  const size_t n = truth.size();
  if (n < 3) return 0.0;
  // Least squares t = a + b k (in s from the first stamp, for the conditioning).
  double sk = 0, st = 0, skk = 0, skt = 0;
  for (size_t k = 0; k < n; ++k) {
    const double t = 1e-6 * static_cast<double>(truth[k].time_us - truth.front().time_us), kk = static_cast<double>(k);
    sk += kk, st += t, skk += kk * kk, skt += kk * t;
  }
  const double nn = static_cast<double>(n);
  const double b = (nn * skt - sk * st) / (nn * skk - sk * sk), a = (st - b * sk) / nn;
  double r2 = 0;
  for (size_t k = 0; k < n; ++k) {
    const double t = 1e-6 * static_cast<double>(truth[k].time_us - truth.front().time_us);
    const double r = t - (a + b * static_cast<double>(k));
    r2 += r * r;
  }
  return std::sqrt(r2 / nn);
}

namespace {
/// The reference's velocity at sample i (m/s): its positions over about 0.5 s around i.
Eigen::Vector2d referenceVelocity(const std::vector<TruthPoint>& truth, size_t i) {
  constexpr int64_t kHalfUs = 250'000;
  size_t a = i, b = i;
  while (a > 0 && truth[i].time_us - truth[a - 1].time_us <= kHalfUs) --a;
  while (b + 1 < truth.size() && truth[b + 1].time_us - truth[i].time_us <= kHalfUs) ++b;
  const double dt = 1e-6 * static_cast<double>(truth[b].time_us - truth[a].time_us);
  if (!(dt > 0)) return Eigen::Vector2d::Zero();
  return Eigen::Vector2d(truth[b].x_m - truth[a].x_m, truth[b].y_m - truth[a].y_m) / dt;
}
}  // namespace

PathErrors pathErrors(const std::vector<CartPose>& poses, const std::vector<TruthPoint>& truth) {
  PathErrors e;
  std::vector<const CartPose*> valid;
  std::vector<int64_t> tp, tt;
  for (const CartPose& p : poses) {
    if (!p.valid) continue;
    valid.push_back(&p);
    tp.push_back(p.time_us);
  }
  for (const TruthPoint& t : truth) tt.push_back(t.time_us);
  if (!std::is_sorted(tp.begin(), tp.end()) || !std::is_sorted(tt.begin(), tt.end())) return e;
  const auto pairs = associate(tt, tp);
  if (pairs.empty()) return e;
  double sum = 0, mx = 0;
  std::vector<double> sigmas;
  int64_t inside = 0, inside_ref = 0, nees_n = 0;
  const double sd_t = referenceTimingSd(truth);
  double nees = 0;
  for (const auto& [i, j] : pairs) {
    const CartPose& p = *valid[j];
    const TruthPoint& t = truth[i];
    const double d = std::hypot(p.x_m - t.x_m, p.y_m - t.y_m);
    sum += d * d;
    mx = std::max(mx, d);
    e.end_m = d;
    e.along.emplace_back(t.distance_m, d);
    // Consistency: the error against the pose's own covariance (row-major x, y, yaw).
    const Eigen::Matrix3d P = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.covariance.data());
    const Eigen::Vector3d err(p.x_m - t.x_m, p.y_m - t.y_m, wrapAngle(p.yaw_rad - t.yaw_rad));
    const Eigen::LLT<Eigen::Matrix2d> pos(P.topLeftCorner<2, 2>());
    if (!P.allFinite() || pos.info() != Eigen::Success || P(0, 0) <= 0 || P(1, 1) <= 0) continue;
    const double m2 = err.head<2>().dot(pos.solve(err.head<2>()));
    sigmas.push_back(std::sqrt(m2));
    if (m2 <= 4.0) ++inside;
    const Eigen::Vector2d v = sd_t > 0 ? referenceVelocity(truth, i) : Eigen::Vector2d::Zero();
    const Eigen::Matrix2d Pr = P.topLeftCorner<2, 2>() + sd_t * sd_t * v * v.transpose();
    if (err.head<2>().dot(Pr.ldlt().solve(err.head<2>())) <= 4.0) ++inside_ref;
    const Eigen::LLT<Eigen::Matrix3d> full(P);
    if (std::isfinite(err(2)) && full.info() == Eigen::Success && P(2, 2) > 0) {
      nees += err.dot(full.solve(err)) / 3.0;
      ++nees_n;
    }
  }
  e.rms_m = std::sqrt(sum / static_cast<double>(pairs.size()));
  e.max_m = mx;
  e.pairs = static_cast<int64_t>(pairs.size());
  if (!sigmas.empty()) {
    Consistency& c = e.consistency;
    c.pairs = static_cast<int64_t>(sigmas.size());
    c.inside_2sigma = static_cast<double>(inside) / static_cast<double>(sigmas.size());
    c.inside_2sigma_ref = static_cast<double>(inside_ref) / static_cast<double>(sigmas.size());
    c.reference_timing_sd_s = sd_t;
    std::nth_element(sigmas.begin(), sigmas.begin() + static_cast<std::ptrdiff_t>(sigmas.size() / 2), sigmas.end());
    c.median_sigma = sigmas[sigmas.size() / 2];
    if (nees_n) c.nees_per_dim = nees / static_cast<double>(nees_n);
  }
  return e;
}

namespace {
/// RMS and end-point position error of a method's valid poses against the truth (pathErrors()).
void positionErrors(const std::vector<CartPose>& poses, const std::vector<TruthPoint>& truth, MethodResult& mr) {
  const PathErrors e = pathErrors(poses, truth);
  if (e.pairs == 0) return;
  mr.rms_position_err_m = e.rms_m;
  mr.end_point_err_m = e.end_m;
  mr.aligned_pairs = e.pairs;
  mr.consistency = e.consistency;
}

/// The same errors against a reference without heading (MethodResult::rotation_deg): the method's positions
/// interpolated to the reference's times, rotated about the start onto it.
void alignedErrors(const std::vector<CartPose>& poses, const std::vector<TruthPoint>& truth, MethodResult& mr) {
  std::vector<const CartPose*> v;
  for (const CartPose& p : poses) {
    if (p.valid) v.push_back(&p);
  }
  std::vector<Eigen::Vector2d> est, ref;
  size_t j = 0;
  for (const TruthPoint& t : truth) {
    if (v.empty() || t.time_us < v.front()->time_us || t.time_us > v.back()->time_us) continue;
    while (j + 1 < v.size() && v[j + 1]->time_us < t.time_us) ++j;
    const CartPose& a = *v[j];
    const CartPose& b = j + 1 < v.size() ? *v[j + 1] : a;
    const double span = static_cast<double>(b.time_us - a.time_us);
    const double w = span > 0 ? static_cast<double>(t.time_us - a.time_us) / span : 0.0;
    est.emplace_back(a.x_m + w * (b.x_m - a.x_m), a.y_m + w * (b.y_m - a.y_m));
    ref.emplace_back(t.x_m, t.y_m);
  }
  if (est.empty()) return;
  // The rotation about the start that best maps est onto ref (least squares).
  double sc = 0, ss = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    sc += est[i].dot(ref[i]);
    ss += est[i].x() * ref[i].y() - est[i].y() * ref[i].x();
  }
  const double th = std::atan2(ss, sc);
  mr.rotation_deg = th * 180.0 / 3.14159265358979323846;
  const Eigen::Matrix2d r = Eigen::Rotation2Dd(th).toRotationMatrix();
  double sum = 0;
  for (size_t i = 0; i < est.size(); ++i) sum += (r * est[i] - ref[i]).squaredNorm();
  mr.rms_position_err_m = std::sqrt(sum / static_cast<double>(est.size()));
  mr.end_err_m = r * est.back() - ref.back();
  mr.end_point_err_m = mr.end_err_m.norm();
  mr.aligned_pairs = static_cast<int64_t>(est.size());
}

}  // namespace

SessionResult evaluate(const SessionData& d, const EvalOptions& opt) {
  SessionResult res;
  res.log_path = d.log_path;
  res.scenario = d.scenario;
  res.seed = d.seed;
  res.direction = d.direction;
  res.has_truth = !d.truth.empty();
  res.truth_has_heading = res.has_truth && std::isfinite(d.truth.back().yaw_rad);
  const bool closed = d.closed || opt.force_closed;
  const bool straight = d.path_kind == "straight" || opt.straight_length_m > 0;
  res.kind = closed ? "closed" : straight ? "straight" : "open";

  // The reference end state: ground truth where there is one, else what the protocol says (closed: back at the
  // start with a whole number of turns; straight: the known length straight ahead).
  Eigen::Vector2d true_end(0, 0);
  double true_yaw = 0.0, true_dist = kNaN;
  if (res.has_truth) {
    const TruthPoint& t = d.truth.back();
    true_end = {t.x_m, t.y_m};
    true_yaw = t.yaw_rad;
    true_dist = t.distance_m;
  } else if (straight && opt.straight_length_m > 0) {
    true_end = {opt.straight_length_m, 0.0};
    true_dist = opt.straight_length_m;
  } else if (!closed) {
    res.note = "no ground truth and no known path: nothing to compare against";
  }
  res.true_length_m = std::isfinite(true_dist) ? true_dist : d.path_length_m;
  const double length = std::isfinite(true_dist) && true_dist > 0 ? true_dist : d.path_length_m;

  for (const auto& [method, poses] : d.poses) {
    MethodResult mr;
    mr.method = method;
    const CartPose* last = nullptr;
    for (auto it = poses.rbegin(); it != poses.rend(); ++it) {
      if (it->valid) {
        last = &*it;
        break;
      }
    }
    if (!last) {
      res.methods.push_back(mr);
      continue;
    }
    mr.valid = true;
    mr.end_distance_m = last->distance_m;
    const MethodInfo* info = methodInfo(method);
    const bool straight_only = info && info->straight_paths_only;
    if (straight && std::isfinite(true_dist)) {
      mr.forward_err_pct = forwardErrorPct(last->distance_m, true_dist);  // Eq. 6
    }
    // A closed method's end is constrained to the start: its Eq. 7-8 are ~0 by construction, not figures.
    if (closed && !straight_only && length > 0 && !endConstrained(method)) {
      mr.end_err_m = Eigen::Vector2d(last->x_m, last->y_m) - true_end;
      mr.return_err_pct = returnPositionErrorPct({last->x_m, last->y_m}, true_end, length);  // Eq. 7
      mr.heading_err_deg = absHeadingErrorDeg(last->yaw_rad, true_yaw);                      // Eq. 8
    }
    if (std::isfinite(true_dist) && true_dist > 0) mr.distance_err_pct = forwardErrorPct(last->distance_m, true_dist);
    if (res.has_truth) (res.truth_has_heading ? positionErrors : alignedErrors)(poses, d.truth, mr);
    res.methods.push_back(mr);
  }
  return res;
}

std::vector<std::string> groupsOf(const SessionResult& r) {
  std::vector<std::string> g;
  if (r.kind == "straight") g.push_back("straight");
  if (r.kind == "closed") {
    g.push_back("closed");
    if (r.direction > 0) g.push_back("closed_cw");
    if (r.direction < 0) g.push_back("closed_ccw");
  }
  return g;
}

std::vector<GroupStats> aggregate(const std::vector<SessionResult>& results) {
  std::map<std::string, std::vector<const SessionResult*>> groups;
  for (const auto& r : results) {
    for (const std::string& g : groupsOf(r)) groups[g].push_back(&r);
  }
  std::vector<GroupStats> out;
  for (const auto& [name, rs] : groups) {
    GroupStats g;
    g.group = name;
    g.sessions = static_cast<int>(rs.size());
    std::map<Method, std::vector<double>> af, sf, rp, hd, dp;
    for (const SessionResult* r : rs) {
      for (const MethodResult& m : r->methods) {
        if (!m.valid) continue;
        if (std::isfinite(m.forward_err_pct)) {
          af[m.method].push_back(std::abs(m.forward_err_pct));
          sf[m.method].push_back(m.forward_err_pct);
        }
        if (std::isfinite(m.return_err_pct)) {
          rp[m.method].push_back(m.return_err_pct);
          hd[m.method].push_back(m.heading_err_deg);
          g.end_errors[m.method].push_back(m.end_err_m);
        }
        if (std::isfinite(m.distance_err_pct)) dp[m.method].push_back(m.distance_err_pct);
      }
    }
    for (auto& [m, v] : af) g.abs_forward_pct[m] = stats(v);
    for (auto& [m, v] : sf) g.signed_forward_pct[m] = stats(v);
    for (auto& [m, v] : rp) g.return_pct[m] = stats(v);
    for (auto& [m, v] : hd) g.heading_deg[m] = stats(v);
    for (auto& [m, v] : dp) g.distance_pct[m] = stats(v);
    out.push_back(std::move(g));
  }
  return out;
}

const std::vector<PaperFigure>& paperFigures() {
  // Ojeda, Rebula, Adamczyk, Kuo, J Biomech 46(13):2316-2319, 2013.
  static const std::vector<PaperFigure> f{
      {"Forward error, 20 straight 20 m walks (Eq. 6)", "straight", Method::kFootRaw, 3.8, kNaN, "%"},
      {"Forward error, 20 straight 20 m walks (Eq. 6)", "straight", Method::kFoot, 2.7, kNaN, "%"},
      {"Return position error d_e/L, 5 CW + 5 CCW loops (Eq. 7)", "closed", Method::kOdom, 1.7, 0.62, "%"},
      {"Return position error d_e/L, 5 CW + 5 CCW loops (Eq. 7)", "closed", Method::kGyro, 0.3, 0.16, "%"},
      {"Absolute heading error at return (Eq. 8)", "closed", Method::kOdom, 10.0, 4.07, "deg"},
      {"Absolute heading error at return (Eq. 8)", "closed", Method::kGyro, 1.7, 1.19, "deg"},
  };
  return f;
}

const std::vector<Target>& targets() {
  static const std::vector<Target> t{
      {{"Forward error, 20 straight 20 m walks (Eq. 6)", "straight", Method::kFoot, 2.0, kNaN, "%"}, false},
      {{"Forward error, 20 straight 20 m walks (Eq. 6)", "straight", Method::kFootSmoothed, 1.0, kNaN, "%"}, false},
      {{"Return position error d_e/L, 5 CW + 5 CCW loops (Eq. 7)", "closed", Method::kFused, 0.10, kNaN, "%"}, true},
      {{"Absolute heading error at return (Eq. 8)", "closed", Method::kFused, 0.5, kNaN, "deg"}, true},
      {{"Return position error d_e/L, 5 CW + 5 CCW loops (Eq. 7)", "closed", Method::kOdom, 0.3, kNaN, "%"}, true},
  };
  return t;
}

}  // namespace mocart::eval
