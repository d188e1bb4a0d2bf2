#include "mocart/tools/gait_report.hpp"
#include "mocart/analysis/metrics.hpp"

#include <stdexcept>
#include "mocart/core/foot_reference.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace mocart::tools::gait_report {

namespace {

std::string fmt(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

/// Decimals for a metric's unit (m: mm resolution, s: ms, steps/min and m/s: two).
int decimalsOf(const std::string& unit) { return unit == "m" || unit == "s" ? 3 : 2; }

std::string diffPct(double v, double truth) {
  if (!std::isfinite(v) || !std::isfinite(truth) || truth == 0) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%+.2f", 100.0 * (v - truth) / truth);
  return b;
}

std::vector<gait::GaitFrame> framesOf(const std::vector<WorldMarkers>& w) {
  std::vector<gait::GaitFrame> out;
  out.reserve(w.size());
  for (const WorldMarkers& f : w) out.push_back({f.time_us, f.markers});
  return out;
}

}  // namespace

gait::FootLabels defaultFeet() {
  const FootConfig c;
  return {c.left_markers, c.right_markers};
}

std::vector<gait::Footfall> truthFootfalls(const std::vector<sim::TruthSample>& truth, const gait::FootLabels& feet) {
  std::vector<gait::Footfall> out;
  for (int side = 0; side < 2; ++side) {
    const int bit = side == 0 ? 1 : 2;
    const std::string heel =
        side == 0 ? (feet.left.empty() ? "" : feet.left[0]) : (feet.right.empty() ? "" : feet.right[0]);
    gait::Footfall cur;
    bool open = false;
    std::vector<double> xs, ys;  // the heel's positions over the stance: the footprint is their median (gait.hpp)
    auto close = [&](int64_t off_us) {
      cur.off_us = off_us;
      if (!xs.empty()) cur.heel_m = {median(xs), median(ys)};
      out.push_back(cur);
      open = false;
    };
    for (size_t k = 0; k < truth.size(); ++k) {
      const bool down = (truth[k].stance & bit) != 0;
      const bool was = k > 0 && (truth[k - 1].stance & bit) != 0;
      if (k > 0 && down && !was) {
        cur = gait::Footfall{};
        cur.foot = side == 0 ? Foot::kLeft : Foot::kRight;
        cur.strike_us = truth[k].time_us;
        open = true;
        xs.clear();
        ys.clear();
      }
      if (open && !down) close(truth[k].time_us);
      if (open && down) {
        for (const Marker& m : truth[k].markers) {
          if (m.label == heel && m.p_m.allFinite()) xs.push_back(m.p_m.x()), ys.push_back(m.p_m.y());
        }
      }
    }
    if (open) close(-1);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const gait::Footfall& a, const gait::Footfall& b) { return a.strike_us < b.strike_us; });
  return out;
}

SessionGait analyse(const std::string& session, const std::vector<WorldMarkers>& smoothed,
                    const std::vector<WorldMarkers>& live, const std::vector<sim::TruthSample>& truth,
                    const gait::FootLabels& feet, const gait::EventConfig& cfg) {
  SessionGait g;
  g.session = session;
  const bool use_smoothed = !smoothed.empty();
  const std::vector<WorldMarkers>& src = use_smoothed ? smoothed : live;
  if (!src.empty()) {
    g.source = use_smoothed ? "MARKERS_WORLD_SMOOTHED" : "MARKERS_WORLD";
    const std::vector<gait::GaitFrame> frames = framesOf(src);
    g.frames = static_cast<int64_t>(frames.size());
    g.first_us = frames.front().time_us;
    g.events = gait::detectEvents(frames, feet, cfg);
    g.strides = gait::strides(gait::footfalls(g.events, frames, feet, cfg), {}, &g.counters);
  }
  if (!truth.empty()) {
    g.has_truth = true;
    g.truth = gait::strides(truthFootfalls(truth, feet), {}, &g.truth_counters);
    if (src.empty()) g.first_us = truth.front().time_us;
  }
  return g;
}

std::string tableMarkdown(const SessionGait& g) {
  std::ostringstream o;
  o << "| metric | unit | left mean | s.d. | CV % | right mean | s.d. | CV % | both mean | s.d. | CV % |"
    << (g.has_truth ? " truth (both) | diff % |" : "") << "\n";
  o << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|" << (g.has_truth ? "---:|---:|" : "") << "\n";
  for (const gait::MetricInfo& m : gait::metrics()) {
    const gait::SideStats s = gait::statsOf(g.strides, m.member);
    const int d = decimalsOf(m.unit);
    o << "| " << m.name << " | " << m.unit;
    for (const gait::Stat* x : {&s.left, &s.right, &s.both})
      o << " | " << fmt(x->mean, d) << " | " << fmt(x->sd, d) << " | " << fmt(x->cv_pct, 1);
    o << " |";
    if (g.has_truth) {
      const gait::Stat t = gait::statsOf(g.truth, m.member).both;
      o << " " << fmt(t.mean, d) << " | " << diffPct(s.both.mean, t.mean) << " |";
    }
    o << "\n";
  }
  int64_t strikes = 0, offs = 0;
  for (const gait::GaitEvent& e : g.events) (e.kind == gait::EventKind::kFootStrike ? strikes : offs)++;
  o << "\n"
    << g.frames << " frames of " << g.source << ": " << strikes << " foot strikes, " << offs << " foot offs, "
    << g.counters.footfalls << " footfalls, " << g.counters.strides << " strides (left "
    << gait::statsOf(g.strides, &gait::Stride::stride_time_s).left.n << ", right "
    << gait::statsOf(g.strides, &gait::Stride::stride_time_s).right.n << "); no stride across "
    << g.counters.not_alternating << " breaks in the left-right alternation (a missed event) and "
    << g.counters.too_long << " gaps longer than 2.5 s.";
  if (g.has_truth)
    o << " Truth: " << g.truth_counters.strides << " strides of the simulation's own footfalls (GROUND_TRUTH).";
  o << "\n";
  return o.str();
}

std::string sessionsMarkdown(const std::vector<SessionGait>& sessions) {
  std::ostringstream o;
  o << "| session | markers | strides | distance m | step length m (truth, diff %) | stride length m | "
       "cadence steps/min (truth, diff %) | speed m/s | step width m |\n";
  o << "|---|---|---:|---:|---|---:|---|---:|---:|\n";
  for (const SessionGait& g : sessions) {
    const auto mean = [&](double gait::Stride::*m) { return gait::statsOf(g.strides, m).both.mean; };
    const auto truth = [&](double gait::Stride::*m) { return gait::statsOf(g.truth, m).both.mean; };
    const double dist = g.strides.empty() ? kNaN : g.strides.back().distance_m;
    auto withTruth = [&](double gait::Stride::*m, int d) {
      std::string s = fmt(mean(m), d);
      if (g.has_truth) s += " (" + fmt(truth(m), d) + ", " + diffPct(mean(m), truth(m)) + ")";
      return s;
    };
    o << "| " << g.session << " | " << (g.source.empty() ? "none" : g.source) << " | " << g.counters.strides << " | "
      << fmt(dist, 1) << " | " << withTruth(&gait::Stride::step_length_m, 3) << " | "
      << fmt(mean(&gait::Stride::stride_length_m), 3) << " | " << withTruth(&gait::Stride::cadence_spm, 2) << " | "
      << fmt(mean(&gait::Stride::speed_mps), 3) << " | " << fmt(mean(&gait::Stride::step_width_m), 3) << " |\n";
  }
  return o.str();
}

std::string sessionsText(const std::vector<SessionGait>& sessions) {
  std::string o;
  for (const SessionGait& g : sessions) {
    const auto mean = [&](const std::vector<gait::Stride>& v, double gait::Stride::*m) {
      return gait::statsOf(v, m).both.mean;
    };
    char b[512];
    std::snprintf(b, sizeof b, "  %-28s %4lld strides  step length %.3f m  cadence %.2f steps/min  speed %.3f m/s",
                  g.session.c_str(), static_cast<long long>(g.counters.strides),
                  mean(g.strides, &gait::Stride::step_length_m), mean(g.strides, &gait::Stride::cadence_spm),
                  mean(g.strides, &gait::Stride::speed_mps));
    o += b;
    if (g.has_truth) {
      const double ts = mean(g.truth, &gait::Stride::step_length_m), tc = mean(g.truth, &gait::Stride::cadence_spm);
      o += "  (truth " + fmt(ts, 3) + " m " + diffPct(mean(g.strides, &gait::Stride::step_length_m), ts) + " %, " +
           fmt(tc, 2) + " steps/min " + diffPct(mean(g.strides, &gait::Stride::cadence_spm), tc) + " %)";
    }
    o += "\n";
  }
  return o;
}

void writeCsv(const SessionGait& g, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << "source,foot,start_s,end_s,distance_m";
  for (const gait::MetricInfo& m : gait::metrics()) f << "," << m.key;
  f << "\n";
  auto rows = [&](const std::vector<gait::Stride>& v, const char* source) {
    for (const gait::Stride& s : v) {
      f << source << "," << (s.foot == Foot::kLeft ? "left" : "right") << ","
        << fmt(static_cast<double>(s.start_us - g.first_us) * 1e-6, 3) << ","
        << fmt(static_cast<double>(s.end_us - g.first_us) * 1e-6, 3) << "," << fmt(s.distance_m, 3);
      for (const gait::MetricInfo& m : gait::metrics()) {
        const double x = s.*m.member;
        f << "," << (std::isfinite(x) ? fmt(x, 4) : "");
      }
      f << "\n";
    }
  };
  rows(g.strides, "detected");
  rows(g.truth, "truth");
  if (!f) throw std::runtime_error("cannot write " + path);
}

}  // namespace mocart::tools::gait_report
