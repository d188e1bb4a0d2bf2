#include "evaluation.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/logio.hpp"

#include <mocart/session_info_t.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>

namespace mocart::eval {

SessionData readSession(const std::string& path) {
  SessionData d;
  d.log_path = path;
  LogReader r(path);
  LogEvent ev;
  while (r.next(ev)) {
    ++d.channel_counts[ev.channel];
    if (!channels::isMocart(ev.channel)) {
      ++d.unknown_channels[ev.channel];
      continue;
    }
    const char* c = ev.channel.c_str();
    if (methodByChannel(ev.channel)) {
      if (auto m = decode<cart_pose_t>(ev.data.data(), ev.data.size())) {
        const CartPose p = fromLcm(*m);
        d.poses[p.method].push_back(p);
      } else {
        ++d.undecodable;
      }
    } else if (!std::strcmp(c, channels::kGroundTruth)) {
      if (auto m = decode<ground_truth_t>(ev.data.data(), ev.data.size())) {
        d.truth.push_back({m->utime, m->x_m, m->y_m, m->yaw_rad, m->distance_m, m->forward_speed_mps});
      } else {
        ++d.undecodable;
      }
    } else if (!std::strcmp(c, channels::kSessionInfo)) {
      if (auto m = decode<session_info_t>(ev.data.data(), ev.data.size())) {
        d.scenario = m->scenario;
        d.seed = m->seed;
        d.path_kind = m->path_kind;
        d.direction = m->direction;
        d.closed = m->closed;
        d.path_length_m = m->path_length_m;
      } else {
        ++d.undecodable;
      }
    }
  }
  d.damage = r.damageReport();
  return d;
}

namespace {

/// Open paths against a reference (see MethodResult::rms_err_m): the method's positions at the reference's times.
void alongPath(const std::vector<CartPose>& poses, const std::vector<TruthPoint>& truth, bool truth_has_heading,
               MethodResult& mr) {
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
  double th = 0.0;
  if (!truth_has_heading) {  // the rotation about the start that best maps est onto ref
    double sc = 0, ss = 0;
    for (size_t i = 0; i < est.size(); ++i)
      sc += est[i].dot(ref[i]), ss += est[i].x() * ref[i].y() - est[i].y() * ref[i].x();
    th = std::atan2(ss, sc);
    mr.rotation_deg = th * 180.0 / 3.14159265358979323846;
  }
  const Eigen::Matrix2d r = Eigen::Rotation2Dd(th).toRotationMatrix();
  double sum = 0;
  for (size_t i = 0; i < est.size(); ++i) sum += (r * est[i] - ref[i]).squaredNorm();
  mr.rms_err_m = std::sqrt(sum / static_cast<double>(est.size()));
  mr.end_err_m = r * est.back() - ref.back();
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
    if (closed && !straight_only && length > 0) {
      mr.end_err_m = Eigen::Vector2d(last->x_m, last->y_m) - true_end;
      mr.return_err_pct = returnPositionErrorPct({last->x_m, last->y_m}, true_end, length);  // Eq. 7
      mr.heading_err_deg = absHeadingErrorDeg(last->yaw_rad, true_yaw);                      // Eq. 8
    }
    if (res.has_truth && !closed) alongPath(poses, d.truth, res.truth_has_heading, mr);
    if (std::isfinite(true_dist) && true_dist > 0) mr.distance_err_pct = forwardErrorPct(last->distance_m, true_dist);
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
