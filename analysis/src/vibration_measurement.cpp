#include "mocart/analysis/vibration_measurement.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <regex>
#include <set>
#include <stdexcept>

namespace mocart::eval::vibration {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::regex stationaryRegex(const Options& opt) {
  try {
    return std::regex(opt.stationary);
  } catch (const std::regex_error& e) {
    throw std::invalid_argument("vibration: the stationary markers' pattern is not a regex ('" + opt.stationary +
                                "'): " + e.what());
  }
}

struct Accum {
  int64_t n = 0;
  double s[3] = {0, 0, 0}, ss[3] = {0, 0, 0};
  void add(const Eigen::Vector3d& v) {
    ++n;
    for (int i = 0; i < 3; ++i) s[i] += v(i), ss[i] += v(i) * v(i);
  }
  AxisSd result() const {
    AxisSd a;
    a.samples = n;
    for (int i = 0; i < 3; ++i) {
      a.sd_m[i] =
          n >= 2 ? std::sqrt(std::max(0.0, (ss[i] - s[i] * s[i] / static_cast<double>(n)) / static_cast<double>(n - 1)))
                 : kNaN;
    }
    return a;
  }
};

double medianInterval(const std::vector<WorldMarkers>& frames) {
  std::vector<double> dt;
  for (size_t i = 1; i < frames.size(); ++i) {
    const double d = 1e-6 * static_cast<double>(frames[i].time_us - frames[i - 1].time_us);
    if (d > 0) dt.push_back(d);
  }
  if (dt.empty()) return kNaN;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

/// The cart's speed at each frame: its pose's displacement over a centred window.
std::vector<double> speeds(const std::vector<WorldMarkers>& f, double window_s) {
  std::vector<double> v(f.size(), kNaN);
  const int64_t half = static_cast<int64_t>(0.5e6 * window_s);
  size_t a = 0, b = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    while (a < i && f[a].time_us < f[i].time_us - half) ++a;
    if (b < i) b = i;
    while (b + 1 < f.size() && f[b + 1].time_us <= f[i].time_us + half) ++b;
    const double dt = 1e-6 * static_cast<double>(f[b].time_us - f[a].time_us);
    if (dt > 0) v[i] = std::hypot(f[b].cart.x_m - f[a].cart.x_m, f[b].cart.y_m - f[a].cart.y_m) / dt;
  }
  return v;
}

struct Sample {
  Eigen::Vector3d p;
  double speed = kNaN;
  bool bridged = false;
};

}  // namespace

double AxisSd::largest() const {
  if (samples < 2) return kNaN;
  return std::max({sd_m[0], sd_m[1], sd_m[2]});
}

std::vector<WorldMarkers> addBack(const std::vector<WorldMarkers>& frames, const std::map<int64_t, Offset>& offsets,
                                  int64_t* restored) {
  std::vector<WorldMarkers> out = frames;
  int64_t n = 0;
  for (WorldMarkers& f : out) {
    const auto it = offsets.find(f.frame_number);
    if (it == offsets.end() || !it->second.applied) continue;
    const double c = std::cos(f.cart.yaw_rad), s = std::sin(f.cart.yaw_rad);
    const Eigen::Vector3d& o = it->second.offset_m;
    const Eigen::Vector3d w(c * o.x() - s * o.y(), s * o.x() + c * o.y(), o.z());
    for (Marker& m : f.markers) {
      if (m.visible) m.p_m += w;
    }
    ++n;
  }
  if (restored) *restored = n;
  return out;
}

std::vector<std::string> stationaryLabels(const std::vector<WorldMarkers>& frames, const Options& opt) {
  const std::regex re = stationaryRegex(opt);
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (const WorldMarkers& f : frames) {
    for (const Marker& m : f.markers) {
      const std::string l = markerLabel(m);
      if (!seen.count(l) && std::regex_search(l, re)) out.push_back(l);
      seen.insert(l);
    }
  }
  return out;
}

namespace {
/// What the runs of every stationary marker add up to.
struct Pooled {
  Accum still, moving;
  std::vector<std::vector<double>> records[3];  ///< per axis, every run's positions (the spectrum's input)
};

/// How the runs are measured.
struct RunSettings {
  const Options& opt;
  signal::Sos sos;  ///< the high-pass
  size_t min_len;   ///< samples: a shorter run is counted, not measured
  size_t edge;      ///< samples either side of a sample that must share its cart state
};

/// A run's high-passed samples pooled by the cart's state: still, moving, or neither (within edge samples of the
/// run's ends, a start or a stop, where the filter's transient is).
void poolSamples(const std::vector<Sample>& run, const std::vector<double> (&axis)[3], const RunSettings& rs,
                 Source& src, Pooled& pooled) {
  const size_t edge = rs.edge;
  // The cart's state per sample (a bridged sample: its predecessor's) and, by prefix sums, whether it stays the
  // same for edge samples either side.
  std::vector<int> moving_before(run.size() + 1, 0), unknown_before(run.size() + 1, 0);
  double speed = kNaN;
  for (size_t i = 0; i < run.size(); ++i) {
    if (!run[i].bridged) speed = run[i].speed;
    moving_before[i + 1] = moving_before[i] + (std::isfinite(speed) && speed >= rs.opt.still_speed_mps);
    unknown_before[i + 1] = unknown_before[i] + !std::isfinite(speed);
  }
  for (size_t i = 0; i < run.size(); ++i) {
    if (run[i].bridged) continue;
    if (i < edge || i + edge >= run.size()) {
      ++src.samples_edge;
      continue;
    }
    const int n = static_cast<int>(2 * edge + 1);
    const int mv = moving_before[i + edge + 1] - moving_before[i - edge];
    if (unknown_before[i + edge + 1] - unknown_before[i - edge] > 0 || (mv != 0 && mv != n)) {
      ++src.samples_transition;
      continue;
    }
    (mv == n ? pooled.moving : pooled.still).add(Eigen::Vector3d(axis[0][i], axis[1][i], axis[2][i]));
  }
}

/// One run of a marker: counted if too short, else kept for the spectrum, high-passed and pooled. Clears it.
void finishRun(std::vector<Sample>& run, const RunSettings& rs, Source& src, Pooled& pooled) {
  if (run.empty()) return;
  if (run.size() < rs.min_len) {
    ++src.runs_short;
    for (const Sample& s : run) src.samples_short += !s.bridged;
    run.clear();
    return;
  }
  ++src.runs;
  std::vector<double> axis[3];
  for (int a = 0; a < 3; ++a) {
    axis[a].reserve(run.size());
    for (const Sample& s : run) axis[a].push_back(s.p(a));
    pooled.records[a].push_back(axis[a]);
    axis[a] = signal::zeroPhase(rs.sos, axis[a]);
  }
  poolSamples(run, axis, rs, src, pooled);
  run.clear();
}

const Marker* findVisible(const WorldMarkers& f, const std::string& label) {
  for (const Marker& m : f.markers) {
    if (m.visible && m.p_m.allFinite() && markerLabel(m) == label) return &m;
  }
  return nullptr;
}

/// One marker's samples in runs: a gap of up to max_gap_frames is bridged (linearly), a longer one ends the run.
void measureMarker(const std::string& label, const std::vector<WorldMarkers>& frames,
                   const std::vector<double>& frame_speed, double rate, const RunSettings& rs, Source& src,
                   Pooled& pooled) {
  std::vector<Sample> run;
  int64_t last_us = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const Marker* mk = findVisible(frames[i], label);
    if (!mk) continue;
    if (!run.empty()) {
      const long missing = std::lround(1e-6 * static_cast<double>(frames[i].time_us - last_us) * rate) - 1;
      if (missing > rs.opt.max_gap_frames) {
        ++src.gaps_split;
        finishRun(run, rs, src, pooled);
      } else if (missing > 0) {
        const Eigen::Vector3d a = run.back().p, b = mk->p_m;
        for (long k = 1; k <= missing; ++k) {
          run.push_back({a + (b - a) * (static_cast<double>(k) / static_cast<double>(missing + 1)), kNaN, true});
          ++src.samples_bridged;
        }
      }
    }
    run.push_back({mk->p_m, frame_speed[i], false});
    last_us = frames[i].time_us;
  }
  finishRun(run, rs, src, pooled);
}

/// The three axes' spectra of every run, summed.
signal::Spectrum axesSpectrum(const std::vector<std::vector<double>> (&records)[3], double rate, int segment) {
  signal::Spectrum sum;
  for (int a = 0; a < 3; ++a) {
    const signal::Spectrum s = signal::welchPooled(records[a], rate, segment);
    if (a == 0) {
      sum = s;
    } else {
      for (size_t k = 0; k < s.density.size() && k < sum.density.size(); ++k) sum.density[k] += s.density[k];
    }
  }
  return sum;
}
}  // namespace

Source measure(const std::string& name, const std::vector<WorldMarkers>& frames, const Options& opt, double rate_hz) {
  Source src;
  src.name = name;
  const double rate = rate_hz > 0 ? rate_hz : 1.0 / medianInterval(frames);
  const std::vector<std::string> labels = stationaryLabels(frames, opt);
  if (labels.empty() || !std::isfinite(rate)) return src;
  if (opt.edge_s < 0 || opt.min_run_s < 0 || opt.max_gap_frames < 0)
    throw std::invalid_argument("vibration: edge, minimum run and gap must not be negative");
  const signal::Sos sos = signal::butterworthHighpass(opt.order, opt.cutoff_hz, rate);
  const RunSettings rs{
      opt, sos, std::max<size_t>(static_cast<size_t>(std::ceil(opt.min_run_s * rate)), signal::defaultPadding(sos) + 1),
      static_cast<size_t>(std::lround(opt.edge_s * rate))};
  const std::vector<double> frame_speed = speeds(frames, opt.speed_window_s);
  Pooled pooled;
  for (const std::string& label : labels) measureMarker(label, frames, frame_speed, rate, rs, src, pooled);
  src.still = pooled.still.result();
  src.moving = pooled.moving.result();
  src.spectrum = axesSpectrum(pooled.records, rate, opt.welch_segment);
  return src;
}

namespace {
/// How a marker stream's sources are named in the report.
struct StreamNames {
  const char* raw;
  const char* compensated;
  const char* raw_restored_what;  ///< the raw source's description when a removed shake was added back
  const char* compensated_what;
  const char* raw_what;  ///< its description when no shake was removed
};
}  // namespace

void measureSession(SessionVibration& sv, const std::vector<WorldMarkers>& world,
                    const std::vector<WorldMarkers>& smoothed, const std::map<int64_t, Offset>& live,
                    const std::map<int64_t, Offset>& offline) {
  const Options& opt = sv.options;
  sv.markers = stationaryLabels(world.empty() ? smoothed : world, opt);
  if (sv.markers.empty()) return;
  sv.rate_hz = 1.0 / medianInterval(world.empty() ? smoothed : world);
  auto add = [&](const std::string& name, const std::string& what, const std::vector<WorldMarkers>& f,
                 int64_t restored) {
    Source s = measure(name, f, opt, sv.rate_hz);
    s.description = what;
    s.frames_restored = restored;
    sv.sources.push_back(std::move(s));
  };
  // A stream as it is and, where a shake was removed from it, with that shake added back (its raw source).
  auto stream = [&](const std::vector<WorldMarkers>& f, int64_t applied, const std::map<int64_t, Offset>& offsets,
                    const StreamNames& n) {
    if (f.empty()) return;
    if (applied > 0) {
      int64_t restored = 0;
      const auto raw = addBack(f, offsets, &restored);
      add(n.raw, n.raw_restored_what, raw, restored);
      add(n.compensated, n.compensated_what, f, 0);
    } else {
      add(n.raw, n.raw_what, f, 0);
    }
  };
  stream(world, sv.vibration_applied, live,
         {"raw", "live compensated", "MARKERS_WORLD with VIBRATION's removed shake added back",
          "MARKERS_WORLD as published (VIBRATION applied)", "MARKERS_WORLD (no shake removed)"});
  stream(smoothed, sv.smoothed_applied, offline,
         {"offline raw", "offline compensated",
          "MARKERS_WORLD_SMOOTHED with VIBRATION_SMOOTHED's removed shake added back",
          "MARKERS_WORLD_SMOOTHED as written (VIBRATION_SMOOTHED applied)",
          "MARKERS_WORLD_SMOOTHED (smoothed poses, no shake removed)"});
}

}  // namespace mocart::eval::vibration
