#include "mocart/analysis/gait.hpp"
#include "mocart/analysis/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace mocart::gait {

namespace {

/// One foot's markers in every frame (NaN where not seen), in label order.
struct FootTrack {
  std::vector<std::vector<Eigen::Vector3d>> p;  // [frame][label]
  std::vector<bool> seen;                       // any marker seen in the frame
};

FootTrack trackOf(const std::vector<GaitFrame>& frames, const std::vector<std::string>& labels) {
  FootTrack t;
  t.p.assign(frames.size(), std::vector<Eigen::Vector3d>(labels.size(), Eigen::Vector3d::Constant(kNaN)));
  t.seen.assign(frames.size(), false);
  for (size_t k = 0; k < frames.size(); ++k) {
    for (const Marker& m : frames[k].markers) {
      if (!m.visible || !m.p_m.allFinite()) continue;
      for (size_t i = 0; i < labels.size(); ++i) {
        if (m.label == labels[i]) {
          t.p[k][i] = m.p_m;
          t.seen[k] = true;
        }
      }
    }
  }
  return t;
}

double seconds(int64_t us) { return static_cast<double>(us) * 1e-6; }

/// The foot centre's velocity in each frame (NaN where it cannot be taken): the mean, over the markers seen at both
/// ends, of the central difference over about cfg.velocity_span_s.
std::vector<Eigen::Vector3d> centreVelocity(const std::vector<GaitFrame>& frames, const FootTrack& t,
                                            const EventConfig& cfg) {
  const size_t n = frames.size();
  std::vector<Eigen::Vector3d> v(n, Eigen::Vector3d::Constant(kNaN));
  const int64_t half_us = static_cast<int64_t>(std::llround(0.5 * cfg.velocity_span_s * 1e6));
  const int64_t gap_us = static_cast<int64_t>(std::llround(cfg.max_gap_s * 1e6));
  for (size_t k = 0; k < n; ++k) {
    if (!t.seen[k]) continue;
    const int64_t tk = frames[k].time_us;
    // The earliest seen frame within half a span before k (else the nearest seen frame before, within max_gap_s).
    size_t a = k;
    for (size_t j = k; j-- > 0;) {
      const int64_t d = tk - frames[j].time_us;
      if ((d > half_us && a != k) || d > gap_us) break;
      if (t.seen[j]) {
        a = j;
        if (d > half_us) break;  // none within half a span: the nearest one
      }
    }
    size_t b = k;
    for (size_t j = k + 1; j < n; ++j) {
      const int64_t d = frames[j].time_us - tk;
      if ((d > half_us && b != k) || d > gap_us) break;
      if (t.seen[j]) {
        b = j;
        if (d > half_us) break;
      }
    }
    if (a == k || b == k) continue;  // a central difference needs both sides
    const double dt = seconds(frames[b].time_us - frames[a].time_us);
    if (!(dt > 0)) continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int used = 0;
    for (size_t i = 0; i < t.p[k].size(); ++i) {
      if (t.p[a][i].allFinite() && t.p[b][i].allFinite()) {
        sum += (t.p[b][i] - t.p[a][i]) / dt;
        ++used;
      }
    }
    if (used > 0) v[k] = sum / used;
  }
  return v;
}

struct Swing {
  size_t first, last, fastest;
};

/// Runs of frames in which the centre's horizontal speed exceeds swing_speed_mps (frames without a velocity do not
/// end a run unless they last longer than max_gap_s), at least min_swing_s long.
std::vector<Swing> swings(const std::vector<GaitFrame>& frames, const std::vector<Eigen::Vector3d>& v,
                          const EventConfig& cfg) {
  std::vector<Swing> out;
  bool in = false;
  Swing cur{0, 0, 0};
  double best = 0;
  int64_t last_valid_us = 0;
  // The first and last frames with a velocity: a swing cut by the recording's start or end may be shorter.
  size_t first_valid = v.size(), last_valid = 0;
  for (size_t k = 0; k < v.size(); ++k) {
    if (v[k].allFinite()) first_valid = std::min(first_valid, k), last_valid = k;
  }
  auto close = [&] {
    const bool cut = cur.first == first_valid || cur.last == last_valid;
    if (in && (cut || seconds(frames[cur.last].time_us - frames[cur.first].time_us) >= cfg.min_swing_s))
      out.push_back(cur);
    in = false;
  };
  for (size_t k = 0; k < frames.size(); ++k) {
    if (!v[k].allFinite()) {
      if (in && seconds(frames[k].time_us - last_valid_us) > cfg.max_gap_s) close();
      continue;
    }
    last_valid_us = frames[k].time_us;
    const double h = v[k].head<2>().norm();
    if (h > cfg.swing_speed_mps) {
      if (!in) {
        in = true;
        cur = {k, k, k};
        best = h;
      }
      cur.last = k;
      if (h > best) best = h, cur.fastest = k;
    } else {
      close();
    }
  }
  close();
  return out;
}

/// The extremum (sign +1: peak, -1: trough) of vz over frames [from, to] that is a local extremum of its valid
/// neighbours and exceeds min_event_vz_mps in magnitude; npos if none.
size_t extremum(const std::vector<Eigen::Vector3d>& v, size_t from, size_t to, double sign, double min_vz) {
  constexpr size_t kNone = static_cast<size_t>(-1);
  size_t best = kNone;
  for (size_t k = from; k <= to && k < v.size(); ++k) {
    if (!v[k].allFinite()) continue;
    if (best == kNone || sign * v[k].z() > sign * v[best].z()) best = k;
  }
  if (best == kNone || !(sign * v[best].z() > min_vz)) return kNone;
  // A local extremum: the nearest frames with a velocity on both sides (an occlusion may lie between) do not pass it.
  size_t prev = best, next = best;
  while (prev > 0 && !v[--prev].allFinite()) {}
  while (next + 1 < v.size() && !v[++next].allFinite()) {}
  if (prev == best || next == best || !v[prev].allFinite() || !v[next].allFinite()) return kNone;
  if (sign * v[prev].z() > sign * v[best].z() || sign * v[next].z() > sign * v[best].z()) return kNone;
  return best;
}

void detectFoot(const std::vector<GaitFrame>& frames, const std::vector<std::string>& labels, Foot foot,
                const EventConfig& cfg, std::vector<GaitEvent>& out) {
  if (labels.empty() || frames.size() < 3) return;
  const FootTrack t = trackOf(frames, labels);
  const std::vector<Eigen::Vector3d> centre = centreVelocity(frames, t, cfg);
  const std::vector<Swing> sw = swings(frames, centre, cfg);
  // The forefoot: every marker but the heel (the first label), whose vertical velocity peaks at the foot off and
  // has its trough at the foot strike (the forefoot still comes down fastest as the heel lands).
  const std::vector<std::string> fore(labels.size() > 1 ? labels.begin() + 1 : labels.begin(), labels.end());
  const std::vector<Eigen::Vector3d> v = centreVelocity(frames, trackOf(frames, fore), cfg);
  const int64_t search_us = static_cast<int64_t>(std::llround(cfg.search_s * 1e6));
  for (size_t i = 0; i < sw.size(); ++i) {
    // Foot off: before the fastest frame, after the previous swing's fastest frame, within search_s of the start.
    size_t from = i > 0 ? sw[i - 1].fastest + 1 : 0;
    while (from < sw[i].first && frames[sw[i].first].time_us - frames[from].time_us > search_us) ++from;
    const size_t off = extremum(v, from, sw[i].fastest, +1.0, cfg.min_event_vz_mps);
    if (off != static_cast<size_t>(-1)) out.push_back({frames[off].time_us, foot, EventKind::kFootOff});
    // Foot strike: after the fastest frame, before the next swing's fastest frame, within search_s of the end.
    size_t to = i + 1 < sw.size() ? sw[i + 1].fastest - 1 : frames.size() - 1;
    while (to > sw[i].last && frames[to].time_us - frames[sw[i].last].time_us > search_us) --to;
    const size_t strike = extremum(v, sw[i].fastest, to, -1.0, cfg.min_event_vz_mps);
    if (strike != static_cast<size_t>(-1)) out.push_back({frames[strike].time_us, foot, EventKind::kFootStrike});
  }
}

}  // namespace

std::vector<GaitEvent> detectEvents(const std::vector<GaitFrame>& frames, const FootLabels& feet,
                                    const EventConfig& cfg) {
  std::vector<GaitEvent> out;
  detectFoot(frames, feet.left, Foot::kLeft, cfg, out);
  detectFoot(frames, feet.right, Foot::kRight, cfg, out);
  std::stable_sort(out.begin(), out.end(), [](const GaitEvent& a, const GaitEvent& b) {
    return a.time_us != b.time_us ? a.time_us < b.time_us : a.foot < b.foot;
  });
  return out;
}

std::vector<Footfall> footfalls(const std::vector<GaitEvent>& events, const std::vector<GaitFrame>& frames,
                                const FootLabels& feet, const EventConfig& cfg) {
  std::vector<Footfall> out;
  const FootTrack tracks[2] = {trackOf(frames, feet.left), trackOf(frames, feet.right)};
  const std::vector<Eigen::Vector3d> vel[2] = {centreVelocity(frames, tracks[0], cfg),
                                               centreVelocity(frames, tracks[1], cfg)};
  for (size_t i = 0; i < events.size(); ++i) {
    const GaitEvent& e = events[i];
    if (e.kind != EventKind::kFootStrike || (e.foot != Foot::kLeft && e.foot != Foot::kRight)) continue;
    Footfall f;
    f.foot = e.foot;
    f.strike_us = e.time_us;
    int64_t end_us = -1;  // the stance's end: the foot off, else the next strike of the foot, else the last frame
    for (size_t j = i + 1; j < events.size(); ++j) {
      if (events[j].foot != e.foot) continue;
      if (events[j].kind == EventKind::kFootOff) f.off_us = events[j].time_us;
      end_us = events[j].time_us;
      break;
    }
    if (end_us < 0 && !frames.empty()) end_us = frames.back().time_us;
    const FootTrack& t = tracks[e.foot == Foot::kLeft ? 0 : 1];
    const std::vector<Eigen::Vector3d>& v = vel[e.foot == Foot::kLeft ? 0 : 1];
    // The footprint: the per-coordinate median of the heel's positions (else of the foot centre's) over the stance:
    // up to the foot off, and in any case up to the next swing's start (the foot, slowed below swing_speed_mps after
    // the strike, is faster again: a foot off and more may have been missed). The median keeps out what is left.
    std::vector<double> hx, hy, cx, cy;
    const auto first = std::lower_bound(frames.begin(), frames.end(), e.time_us,
                                        [](const GaitFrame& fr, int64_t us) { return fr.time_us < us; });
    bool slowed = false;
    int64_t swing_us = -1;  // the next swing's start
    for (auto it = first; it != frames.end() && it->time_us <= end_us; ++it) {
      const size_t k = static_cast<size_t>(it - frames.begin());
      if (v[k].allFinite()) {
        const bool fast = v[k].head<2>().norm() > cfg.swing_speed_mps;
        if (slowed && fast) {
          swing_us = it->time_us;
          break;
        }
        slowed = slowed || !fast;
      }
      const auto& p = t.p[k];
      if (!p.empty() && p[0].allFinite()) hx.push_back(p[0].x()), hy.push_back(p[0].y());
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      int m = 0;
      for (const Eigen::Vector3d& q : p) {
        if (q.allFinite()) c += q.head<2>(), ++m;
      }
      if (m > 0) cx.push_back(c.x() / m), cy.push_back(c.y() / m);
    }
    // A foot off belongs to this stance only if it is near the next swing's start (not a later swing's).
    const int64_t search_us = static_cast<int64_t>(std::llround(cfg.search_s * 1e6));
    if (f.off_us >= 0 && swing_us >= 0 && f.off_us > swing_us + search_us) f.off_us = -1;
    if (!hx.empty())
      f.heel_m = {median(hx), median(hy)};
    else if (!cx.empty())
      f.heel_m = {median(cx), median(cy)};
    out.push_back(f);
  }
  return out;
}

std::vector<Stride> strides(const std::vector<Footfall>& falls_in, const StrideConfig& cfg, StrideCounters* counters) {
  std::vector<Footfall> falls = falls_in;
  std::stable_sort(falls.begin(), falls.end(),
                   [](const Footfall& a, const Footfall& b) { return a.strike_us < b.strike_us; });
  StrideCounters c;
  c.footfalls = static_cast<int64_t>(falls.size());
  std::vector<Stride> out;
  std::vector<double> dist(falls.size(), 0.0);  // distance walked at each footfall, m
  for (size_t i = 0; i < falls.size(); ++i) {
    if (i > 0) {
      const Eigen::Vector2d d = falls[i].heel_m - falls[i - 1].heel_m;
      dist[i] = dist[i - 1] + (d.allFinite() ? d.norm() : 0.0);  // replaced by the step length below when known
    }
    size_t j = i;
    while (j-- > 0 && falls[j].foot != falls[i].foot) {}
    if (j == static_cast<size_t>(-1)) continue;  // the foot's first footfall
    const Footfall& a = falls[j];
    const Footfall& b = falls[i];
    if (seconds(b.strike_us - a.strike_us) > cfg.max_stride_s) {
      ++c.too_long;
      continue;
    }
    if (i - j != 2) {
      ++c.not_alternating;
      continue;
    }
    const Footfall& o = falls[j + 1];
    Stride s;
    s.foot = b.foot;
    s.start_us = a.strike_us;
    s.end_us = b.strike_us;
    s.stride_time_s = seconds(b.strike_us - a.strike_us);
    s.step_time_s = seconds(b.strike_us - o.strike_us);
    if (s.step_time_s > 0) s.cadence_spm = 60.0 / s.step_time_s;
    const Eigen::Vector2d d = b.heel_m - a.heel_m;
    if (d.allFinite() && o.heel_m.allFinite() && d.norm() > 0) {
      const Eigen::Vector2d u = d / d.norm();
      s.stride_length_m = d.norm();
      s.step_length_m = (b.heel_m - o.heel_m).dot(u);
      const Eigen::Vector2d r = o.heel_m - a.heel_m;
      s.step_width_m = std::abs(u.x() * r.y() - u.y() * r.x());
      if (s.stride_time_s > 0) s.speed_mps = s.stride_length_m / s.stride_time_s;
      dist[i] = dist[i - 1] + s.step_length_m;
    }
    if (a.off_us >= a.strike_us && a.off_us <= b.strike_us) {
      s.stance_s = seconds(a.off_us - a.strike_us);
      s.swing_s = seconds(b.strike_us - a.off_us);
    }
    s.distance_m = dist[j];
    out.push_back(s);
  }
  c.strides = static_cast<int64_t>(out.size());
  if (counters) *counters = c;
  return out;
}

const std::vector<MetricInfo>& metrics() {
  static const std::vector<MetricInfo> m{
      {"step_length_m", "step length", "m", &Stride::step_length_m},
      {"stride_length_m", "stride length", "m", &Stride::stride_length_m},
      {"step_width_m", "step width", "m", &Stride::step_width_m},
      {"stride_time_s", "stride time", "s", &Stride::stride_time_s},
      {"step_time_s", "step time", "s", &Stride::step_time_s},
      {"cadence_spm", "cadence", "steps/min", &Stride::cadence_spm},
      {"speed_mps", "speed", "m/s", &Stride::speed_mps},
      {"stance_s", "stance time", "s", &Stride::stance_s},
      {"swing_s", "swing time", "s", &Stride::swing_s},
  };
  return m;
}

Stat statOf(const std::vector<double>& values) {
  Stat s;
  double sum = 0;
  for (double x : values) {
    if (std::isfinite(x)) sum += x, ++s.n;
  }
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  if (s.n > 1) {
    double ss = 0;
    for (double x : values) {
      if (std::isfinite(x)) ss += (x - s.mean) * (x - s.mean);
    }
    s.sd = std::sqrt(ss / (s.n - 1));
    if (s.mean != 0) s.cv_pct = 100.0 * s.sd / std::abs(s.mean);
  }
  return s;
}

SideStats statsOf(const std::vector<Stride>& s, double Stride::*member) {
  std::vector<double> l, r, b;
  for (const Stride& x : s) {
    (x.foot == Foot::kLeft ? l : r).push_back(x.*member);
    b.push_back(x.*member);
  }
  SideStats out{statOf(l), statOf(r), statOf(b)};
  if (member == &Stride::cadence_spm) {
    // Steps per minute of walking: 60 / the mean step time (the mean of 60 / step time would grow with the timing
    // noise of the events, E[1/t] > 1/E[t]); the s.d. is the per-stride values'.
    const SideStats t = statsOf(s, &Stride::step_time_s);
    for (auto [c, st] :
         {std::pair{&out.left, &t.left}, std::pair{&out.right, &t.right}, std::pair{&out.both, &t.both}}) {
      if (c->n > 0 && st->mean > 0) {
        c->mean = 60.0 / st->mean;
        if (std::isfinite(c->sd)) c->cv_pct = 100.0 * c->sd / c->mean;
      }
    }
  }
  return out;
}

}  // namespace mocart::gait
