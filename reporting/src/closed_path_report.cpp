#include "mocart/reporting/closed_path_report.hpp"

#include "mocart/core/loop_closure.hpp"
#include "mocart/reporting/format.hpp"
#include "mocart/reporting/plots.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace mocart::eval {

namespace {

/// The pairs the section compares: the unconstrained method and its closed variant.
constexpr double kTrajectoryMagnification = 20.0;  // the trajectory figure's errors, drawn this many times larger

/// The pairs the section compares: the unconstrained method and its closed variant (fused_closed is the smoother
/// with the constraint: against fused_smoothed, and against the live filter for reference).
constexpr std::pair<Method, Method> kPairs[] = {{Method::kGyro, Method::kGyroClosed},
                                                {Method::kFusedSmoothed, Method::kFusedClosed},
                                                {Method::kFused, Method::kFusedClosed}};

using reporting::fixed;

Rgb colourOf(Method m) {
  const MethodInfo* i = methodInfo(m);
  return i ? i->colour : Rgb{0, 0, 0};
}

double meanOf(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

}  // namespace

void ClosedPathReport::add(const SessionData& d, const SessionResult& r, bool calibrated, const std::string& dir) {
  if (r.kind != "closed" || d.truth.empty() || !r.truth_has_heading) return;
  if (!d.poses.count(Method::kGyroClosed) && !d.poses.count(Method::kFusedClosed)) return;
  Session s{r.scenario, r.seed, calibrated, {}};
  std::map<Method, PathErrors> full;
  for (const auto& [before, after] : kPairs) {
    for (const Method m : {before, after}) {
      auto it = d.poses.find(m);
      if (it == d.poses.end()) continue;
      full[m] = pathErrors(it->second, d.truth);
      s.errors[m] = full[m];
      s.errors[m].along.clear();
    }
  }
  sessions_.push_back(std::move(s));
  if (dir.empty() || plotted_[calibrated ? 1 : 0]) return;
  plotted_[calibrated ? 1 : 0] = true;
  const std::string what = calibrated ? "calibrated" : "nominal";
  const std::string t = r.scenario + " seed " + std::to_string(r.seed) + " (" + what + ")";
  // Both trajectories: the truth and each method before and after, each pose drawn at the truth's position plus its
  // error magnified (centimetres on a 36 m loop are invisible otherwise).
  std::vector<PlotSeries> traj;
  PlotSeries truth{"ground truth", {0, 0, 0}, {}, 3};
  for (const TruthPoint& p : d.truth) truth.points.emplace_back(p.x_m, p.y_m);
  traj.push_back(truth);
  std::vector<int64_t> tt;
  for (const TruthPoint& p : d.truth) tt.push_back(p.time_us);
  for (const Method m : {Method::kGyro, Method::kGyroClosed, Method::kFused, Method::kFusedClosed}) {
    auto it = d.poses.find(m);
    if (it == d.poses.end()) continue;
    std::vector<const CartPose*> valid;
    std::vector<int64_t> tp;
    for (const CartPose& p : it->second) {
      if (p.valid) valid.push_back(&p), tp.push_back(p.time_us);
    }
    if (!std::is_sorted(tp.begin(), tp.end())) continue;
    PlotSeries ps{methodName(m), colourOf(m), {}, 2};
    for (const auto& [i, j] : associate(tt, tp)) {
      const TruthPoint& q = d.truth[i];
      ps.points.emplace_back(q.x_m + kTrajectoryMagnification * (valid[j]->x_m - q.x_m),
                             q.y_m + kTrajectoryMagnification * (valid[j]->y_m - q.y_m));
    }
    traj.push_back(ps);
  }
  const std::string mag = fixed(kTrajectoryMagnification, 0);
  const std::string a = "closed_path_trajectory_" + what + ".png";
  plotSeries(traj, dir + "/" + a, t + ": trajectories, errors magnified " + mag + "x", "x (m)", "y (m)", true);
  figures_[a] = t +
                ": ground truth and the gyro and fused trajectories before and after the end constraint (each "
                "position error magnified " +
                mag + "x)";
  // The error along the path, before and after.
  std::vector<PlotSeries> err;
  for (const Method m : {Method::kGyro, Method::kGyroClosed, Method::kFusedSmoothed, Method::kFusedClosed}) {
    auto it = full.find(m);
    if (it == full.end()) continue;
    PlotSeries ps{methodName(m), colourOf(m), {}, 2};
    for (size_t i = 0; i < it->second.along.size(); i += 5) ps.points.push_back(it->second.along[i]);
    err.push_back(ps);
  }
  const std::string b = "closed_path_error_" + what + ".png";
  plotSeries(err, dir + "/" + b, t + ": position error along the path", "distance travelled (m, truth)",
             "position error (m)", false, 1000, 600);
  figures_[b] = t + ": position error against ground truth along the path, before and after the end constraint";
}

std::vector<ClosedPathReport::Row> ClosedPathReport::rows() const {
  std::vector<Row> out;
  for (const bool cal : {false, true}) {
    for (const auto& [before, after] : kPairs) {
      Row row;
      row.parameters = cal ? "calibrated" : "nominal";
      row.before = before;
      row.after = after;
      std::vector<double> rb, mb, ra, ma, eb, ea;
      for (const Session& s : sessions_) {
        if (s.calibrated != cal) continue;
        auto b = s.errors.find(before), a = s.errors.find(after);
        if (b == s.errors.end() || a == s.errors.end() || !std::isfinite(b->second.rms_m) ||
            !std::isfinite(a->second.rms_m))
          continue;
        rb.push_back(b->second.rms_m), mb.push_back(b->second.max_m), eb.push_back(b->second.end_m);
        ra.push_back(a->second.rms_m), ma.push_back(a->second.max_m), ea.push_back(a->second.end_m);
        if (a->second.rms_m > b->second.rms_m) ++row.worse_sessions;
      }
      if (rb.empty()) continue;
      row.sessions = static_cast<int>(rb.size());
      row.rms_before_m = meanOf(rb), row.max_before_m = meanOf(mb);
      row.rms_after_m = meanOf(ra), row.max_after_m = meanOf(ma);
      row.end_before_m = meanOf(eb), row.end_after_m = meanOf(ea);
      row.ratio = row.rms_after_m > 0 ? row.rms_before_m / row.rms_after_m : kNaN;
      row.goal_met = std::isfinite(row.ratio) && row.ratio >= kClosedPathGoalFactor;
      out.push_back(row);
    }
  }
  return out;
}

std::string ClosedPathReport::markdown() const {
  const auto rs = rows();
  if (rs.empty()) return "";
  std::ostringstream os;
  os << "## Closed paths\n\n"
     << "A closed path's end error spread over the path (docs/closed_path.md). At the end of a closed session "
        "(SESSION_INFO says so, or the cart returns to its start and stands still), `mocart-offline` adds one "
        "measurement at the last step: the cart is back on its start mark within `estimator.closed_path.position_sd_m` "
        "and, when that is known (`closed_path.heading` same, or auto and the method's net turn within "
        "`heading_gate_sigma` of whole turns; mocart-offline's log says which), at its start heading plus whole turns "
        "within `heading_sd_deg`. A fixed-interval smoother then moves every "
        "pose by its error's cross-covariance with the end, so the correction follows how each method's uncertainty "
        "grew (a bias error's heading error grows with time, its position error with the lever arm), not time: "
        "`gyro_closed` from an error-state model along the gyro track (bias, gyro and wheel scale, angle random walk, "
        "rolling noise), `fused_closed` from the fused filter's own RTS smoother. Their return and heading errors at "
        "return (Eq. 7-8) are ~0 by construction and are left out of the tables above; their figure is the position "
        "error along the whole path against ground truth (evo's association, as every RMS in this report). Mean over "
        "the sessions of each one's RMS and largest error; the goal: RMS down at least "
     << fixed(kClosedPathGoalFactor, 0)
     << "x; a correction that makes a session's RMS worse than its method's without it is a failure (last column).\n\n"
     << "| parameters | sessions | before | RMS (m) | largest (m) | at the end (m) | after | RMS (m) | largest (m) | "
        "at "
        "the end (m) | RMS before / after | goal (>= "
     << fixed(kClosedPathGoalFactor, 0) << "x) | made worse |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rs) {
    os << "| " << r.parameters << " | " << r.sessions << " | " << methodName(r.before) << " | "
       << fixed(r.rms_before_m, 3) << " | " << fixed(r.max_before_m, 3) << " | " << fixed(r.end_before_m, 3) << " | "
       << methodName(r.after) << " | " << fixed(r.rms_after_m, 3) << " | " << fixed(r.max_after_m, 3) << " | "
       << fixed(r.end_after_m, 3) << " | " << fixed(r.ratio, 2) << "x | " << (r.goal_met ? "met" : "NOT met") << " | "
       << (r.worse_sessions
               ? "**FAILED: " + std::to_string(r.worse_sessions) + " of " + std::to_string(r.sessions) + " sessions**"
               : std::string("none"))
       << " |\n";
  }
  os << "\n";
  for (const auto& [png, caption] : figures_) os << "![" << caption << "](" << png << ")\n\n";
  return os.str();
}

std::string ClosedPathReport::text() const {
  std::string o;
  for (const Row& r : rows()) {
    char b[480];
    std::snprintf(b, sizeof b,
                  "  %-10s %-14s RMS %.3f m (largest %.3f, end %.3f)  ->  %-12s RMS %.3f m (largest %.3f, end "
                  "%.3f): %.2fx, goal %.0fx %s [%d sessions]%s\n",
                  r.parameters.c_str(), methodName(r.before), r.rms_before_m, r.max_before_m, r.end_before_m,
                  methodName(r.after), r.rms_after_m, r.max_after_m, r.end_after_m, r.ratio, kClosedPathGoalFactor,
                  r.goal_met ? "met" : "NOT met", r.sessions,
                  r.worse_sessions ? (", FAILED: made worse in " + std::to_string(r.worse_sessions)).c_str() : "");
    o += b;
  }
  return o;
}

std::string ClosedPathReport::json() const {
  nlohmann::json a = nlohmann::json::array();
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  for (const Row& r : rows()) {
    a.push_back({{"parameters", r.parameters},
                 {"sessions", r.sessions},
                 {"before", methodName(r.before)},
                 {"after", methodName(r.after)},
                 {"rms_before_m", num(r.rms_before_m)},
                 {"max_before_m", num(r.max_before_m)},
                 {"rms_after_m", num(r.rms_after_m)},
                 {"max_after_m", num(r.max_after_m)},
                 {"ratio", num(r.ratio)},
                 {"end_before_m", num(r.end_before_m)},
                 {"end_after_m", num(r.end_after_m)},
                 {"worse_sessions", r.worse_sessions},
                 {"goal_factor", kClosedPathGoalFactor},
                 {"goal_met", r.goal_met}});
  }
  return a.dump();
}

}  // namespace mocart::eval
