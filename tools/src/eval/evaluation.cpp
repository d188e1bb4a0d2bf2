#include "evaluation.hpp"

#include "mocart/core/geometry.hpp"
#include "mocart/core/loop_closure.hpp"
#include "mocart/tools/session_log.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace mocart::eval {

SessionData readSession(const std::string& path) {
  tools::session_log::ReadOptions ro;  // poses, truth's poses and SESSION_INFO only
  ro.markers = false;
  ro.mocap = false;
  ro.truth_markers = false;
  tools::session_log::SessionLog s = tools::session_log::read(path, ro);
  SessionData d;
  d.log_path = path;
  if (s.info) {
    d.scenario = s.info->scenario;
    d.seed = s.info->seed;
    d.path_kind = s.info->path_kind;
    d.direction = s.info->direction;
    d.closed = s.info->closed;
    d.path_length_m = s.info->path_length_m;
  }
  d.truth.reserve(s.truth.size());
  for (const auto& t : s.truth) d.truth.push_back({t.time_us, t.x_m, t.y_m, t.yaw_rad, t.distance_m, t.speed_mps});
  d.poses = std::move(s.poses);
  d.channel_counts = std::move(s.channel_counts);
  d.unknown_channels = std::move(s.unknown_channels);
  d.undecodable = s.undecodableTotal();
  d.damage = s.damage;
  return d;
}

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
  for (const auto& [i, j] : pairs) {
    const double d = std::hypot(valid[j]->x_m - truth[i].x_m, valid[j]->y_m - truth[i].y_m);
    sum += d * d;
    mx = std::max(mx, d);
    e.end_m = d;
    e.along.emplace_back(truth[i].distance_m, d);
  }
  e.rms_m = std::sqrt(sum / static_cast<double>(pairs.size()));
  e.max_m = mx;
  e.pairs = static_cast<int64_t>(pairs.size());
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

std::vector<GroupStats> aggregate(const std::vector<SessionResult>& results) {
  std::map<std::string, std::vector<const SessionResult*>> groups;
  for (const auto& r : results) {
    if (r.kind == "straight") groups["straight"].push_back(&r);
    if (r.kind == "closed") {
      groups["closed"].push_back(&r);
      if (r.direction > 0) groups["closed_cw"].push_back(&r);
      if (r.direction < 0) groups["closed_ccw"].push_back(&r);
    }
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
