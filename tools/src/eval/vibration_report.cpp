#include "vibration_report.hpp"

#include "mocart/convert.hpp"
#include "mocart/logio.hpp"
#include "mocart/tools/regex.hpp"
#include "mocart/tools/session_log.hpp"
#include "plots.hpp"

#include <mocart/markers_world_t.hpp>
#include <mocart/vibration_t.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <regex>
#include <set>
#include <stdexcept>

namespace mocart::eval::vibration {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The channels (vibration_t.lcm; the estimator publishes VIBRATION, mocart-offline VIBRATION_SMOOTHED).
constexpr const char* kVibration = "VIBRATION";
constexpr const char* kVibrationSmoothed = "VIBRATION_SMOOTHED";
constexpr const char* kMarkersWorld = "MARKERS_WORLD";
constexpr const char* kMarkersWorldSmoothed = "MARKERS_WORLD_SMOOTHED";

/// vibration_t has no variable-length field: well formed means exactly its encoded size and its fingerprint (the
/// generated decoder checks the latter).
std::optional<vibration_t> decodeVibration(const std::vector<uint8_t>& d) {
  vibration_t m{};
  if (static_cast<int>(d.size()) != m.getEncodedSize()) return std::nullopt;
  try {
    if (m.decode(d.data(), 0, static_cast<int>(d.size())) < 0) return std::nullopt;
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return m;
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

std::string fmtMm(double m, int prec) {
  if (!std::isfinite(m)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", prec, 1e3 * m);
  return b;
}

std::string fmtNum(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json axisJson(const AxisSd& a) {
  return {{"samples", a.samples},
          {"sd_m", {num(a.sd_m[0]), num(a.sd_m[1]), num(a.sd_m[2])}},
          {"largest_m", num(a.largest())}};
}

std::string filterSentence(const Options& o) {
  char b[600];
  std::snprintf(b, sizeof b,
                "Butterworth high-pass, order %d, cut-off %g Hz, run forward and backward (zero phase: -6 dB at the "
                "cut-off, %d dB/decade below it; odd reflection padding), %g s discarded at each end of every visible "
                "run and around every start and stop of the cart, runs shorter than %g s dropped, gaps of up to %d "
                "frames bridged (interpolated, not counted). "
                "Still: the cart's speed below %g m/s (its pose's displacement over %g s); moving otherwise",
                o.order, o.cutoff_hz, 40 * o.order, o.edge_s, o.min_run_s, o.max_gap_frames, o.still_speed_mps,
                o.speed_window_s);
  return b;
}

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
  const std::regex re = tools::channelRegex(opt.stationary, "--stationary");
  std::vector<std::string> out;
  std::set<std::string> seen;
  for (const WorldMarkers& f : frames) {
    for (const Marker& m : f.markers) {
      const std::string l = tools::session_log::labelOf(m);
      if (!seen.count(l) && std::regex_search(l, re)) out.push_back(l);
      seen.insert(l);
    }
  }
  return out;
}

Source measure(const std::string& name, const std::vector<WorldMarkers>& frames, const Options& opt, double rate_hz) {
  Source src;
  src.name = name;
  const double rate = rate_hz > 0 ? rate_hz : 1.0 / medianInterval(frames);
  const std::vector<std::string> labels = stationaryLabels(frames, opt);
  if (labels.empty() || !std::isfinite(rate)) return src;
  if (opt.edge_s < 0 || opt.min_run_s < 0 || opt.max_gap_frames < 0)
    throw std::invalid_argument("vibration: edge, minimum run and gap must not be negative");
  const signal::Sos sos = signal::butterworthHighpass(opt.order, opt.cutoff_hz, rate);
  const std::vector<double> frame_speed = speeds(frames, opt.speed_window_s);
  const size_t min_len =
      std::max<size_t>(static_cast<size_t>(std::ceil(opt.min_run_s * rate)), signal::defaultPadding(sos) + 1);
  const size_t edge = static_cast<size_t>(std::lround(opt.edge_s * rate));
  Accum still, moving;
  std::vector<std::vector<double>> records[3];

  auto finish = [&](std::vector<Sample>& run) {
    if (run.empty()) return;
    if (run.size() < min_len) {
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
      records[a].push_back(axis[a]);
      axis[a] = signal::zeroPhase(sos, axis[a]);
    }
    // The cart's state per sample (a bridged sample: its predecessor's) and, by prefix sums, whether it stays the
    // same for edge samples either side: the filter's transient at a start or stop is pooled in neither.
    std::vector<int> moving_before(run.size() + 1, 0), unknown_before(run.size() + 1, 0);
    double speed = kNaN;
    for (size_t i = 0; i < run.size(); ++i) {
      if (!run[i].bridged) speed = run[i].speed;
      moving_before[i + 1] = moving_before[i] + (std::isfinite(speed) && speed >= opt.still_speed_mps);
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
      (mv == n ? moving : still).add(Eigen::Vector3d(axis[0][i], axis[1][i], axis[2][i]));
    }
    run.clear();
  };

  for (const std::string& label : labels) {
    std::vector<Sample> run;
    int64_t last_us = 0;
    for (size_t i = 0; i < frames.size(); ++i) {
      const Marker* mk = nullptr;
      for (const Marker& m : frames[i].markers) {
        if (m.visible && m.p_m.allFinite() && tools::session_log::labelOf(m) == label) {
          mk = &m;
          break;
        }
      }
      if (!mk) continue;
      if (!run.empty()) {
        const long missing = std::lround(1e-6 * static_cast<double>(frames[i].time_us - last_us) * rate) - 1;
        if (missing > opt.max_gap_frames) {
          ++src.gaps_split;
          finish(run);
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
    finish(run);
  }
  src.still = still.result();
  src.moving = moving.result();
  for (int a = 0; a < 3; ++a) {
    const signal::Spectrum s = signal::welchPooled(records[a], rate, opt.welch_segment);
    if (a == 0) {
      src.spectrum = s;
    } else {
      for (size_t k = 0; k < s.density.size() && k < src.spectrum.density.size(); ++k)
        src.spectrum.density[k] += s.density[k];
    }
  }
  return src;
}

SessionVibration analyseLog(const std::string& path, const Options& opt, const std::string& report_dir) {
  SessionVibration sv;
  sv.log_path = path;
  sv.options = opt;
  sv.session = std::filesystem::path(path).filename().string();
  if (sv.session.size() > 7 && sv.session.compare(sv.session.size() - 7, 7, ".lcmlog") == 0)
    sv.session.resize(sv.session.size() - 7);
  std::vector<WorldMarkers> world, smoothed;
  std::map<int64_t, Offset> live, offline;
  LogReader r(path);
  LogEvent ev;
  while (r.next(ev)) {
    const bool w = ev.channel == kMarkersWorld, ws = ev.channel == kMarkersWorldSmoothed;
    const bool v = ev.channel == kVibration, vs = ev.channel == kVibrationSmoothed;
    if (w || ws) {
      if (auto m = decode<markers_world_t>(ev.data.data(), ev.data.size())) {
        (w ? world : smoothed).push_back(fromLcm(*m));
      } else {
        ++sv.undecodable;
      }
    } else if (v || vs) {
      if (auto m = decodeVibration(ev.data)) {
        Offset o;
        o.applied = m->applied && m->valid;
        o.offset_m = Eigen::Vector3d(m->offset_m[0], m->offset_m[1], m->offset_m[2]);
        (v ? live : offline)[m->frame_number] = o;
        ++(v ? sv.vibration_messages : sv.smoothed_messages);
        if (o.applied) ++(v ? sv.vibration_applied : sv.smoothed_applied);
      } else {
        ++sv.undecodable;
      }
    }
  }
  sv.markers = stationaryLabels(world.empty() ? smoothed : world, opt);
  if (sv.markers.empty()) return sv;
  sv.rate_hz = 1.0 / medianInterval(world.empty() ? smoothed : world);
  auto add = [&](const std::string& name, const std::string& what, const std::vector<WorldMarkers>& f,
                 int64_t restored) {
    Source s = measure(name, f, opt, sv.rate_hz);
    s.description = what;
    s.frames_restored = restored;
    sv.sources.push_back(std::move(s));
  };
  if (!world.empty()) {
    if (sv.vibration_applied > 0) {
      int64_t n = 0;
      const auto raw = addBack(world, live, &n);
      add("raw", "MARKERS_WORLD with VIBRATION's removed shake added back", raw, n);
      add("live compensated", "MARKERS_WORLD as published (VIBRATION applied)", world, 0);
    } else {
      add("raw", "MARKERS_WORLD (no shake removed)", world, 0);
    }
  }
  if (!smoothed.empty()) {
    if (sv.smoothed_applied > 0) {
      int64_t n = 0;
      const auto raw = addBack(smoothed, offline, &n);
      add("offline raw", "MARKERS_WORLD_SMOOTHED with VIBRATION_SMOOTHED's removed shake added back", raw, n);
      add("offline compensated", "MARKERS_WORLD_SMOOTHED as written (VIBRATION_SMOOTHED applied)", smoothed, 0);
    } else {
      add("offline raw", "MARKERS_WORLD_SMOOTHED (smoothed poses, no shake removed)", smoothed, 0);
    }
  }
  if (!report_dir.empty()) {
    std::vector<std::pair<std::string, const signal::Spectrum*>> curves;
    for (const Source& s : sv.sources) {
      if (s.spectrum.segments > 0) curves.push_back({s.name, &s.spectrum});
    }
    if (!curves.empty()) {
      sv.spectrum_png = "vibration_spectrum_" + sv.session + ".png";
      plotSpectra(curves, opt.cutoff_hz, report_dir + "/" + sv.spectrum_png,
                  sv.session + ": stationary markers' position PSD (x+y+z)");
    }
  }
  return sv;
}

std::string markdown(const std::vector<SessionVibration>& sessions) {
  std::string o;
  for (const SessionVibration& sv : sessions) {
    if (sv.markers.empty()) continue;
    if (o.empty()) {
      o = "## Vibration\n\nThe paper: \"We used the moving cart to collect position data of a stationary object. Those "
          "data were high-pass filtered to focus on vibration-induced noise, yielding standard deviations of up to "
          "2.27 mm, as opposed to 0.024 mm with the cart not moving.\" Here: every stationary marker (label matching "
          "`" +
          sv.options.stationary + "`) in the world frame, each visible run filtered: " + filterSentence(sv.options) +
          ". Standard deviations per world axis, pooled over the markers and runs, mm; \"largest\" is the largest "
          "axis (the paper's \"up to\"). docs/vibration.md.\n\n";
    }
    char b[200];
    std::snprintf(b, sizeof b, "%.1f", sv.rate_hz);
    o += "### " + sv.session + "\n\nStationary markers: ";
    for (size_t i = 0; i < sv.markers.size(); ++i) o += (i ? ", " : "") + sv.markers[i];
    o += " (" + std::string(b) + " Hz).\n\n";
    o += "| column | still x | still y | still z | **still, largest** | moving x | moving y | moving z | **moving, "
         "largest** | samples still / moving | runs (dropped) |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    o += "| paper | | | | **" + fmtMm(kPaperStillM, 3) + "** | | | | **" + fmtMm(kPaperMovingM, 2) +
         "** (up to) | | |\n";
    for (const Source& s : sv.sources) {
      o += "| " + s.name + " | " + fmtMm(s.still.sd_m[0], 3) + " | " + fmtMm(s.still.sd_m[1], 3) + " | " +
           fmtMm(s.still.sd_m[2], 3) + " | **" + fmtMm(s.still.largest(), 3) + "** | " + fmtMm(s.moving.sd_m[0], 3) +
           " | " + fmtMm(s.moving.sd_m[1], 3) + " | " + fmtMm(s.moving.sd_m[2], 3) + " | **" +
           fmtMm(s.moving.largest(), 3) + "** | " + std::to_string(s.still.samples) + " / " +
           std::to_string(s.moving.samples) + " | " + std::to_string(s.runs) + " (" + std::to_string(s.runs_short) +
           ") |\n";
    }
    o += "\n";
    for (const Source& s : sv.sources) {
      o += "- " + s.name + ": " + s.description + "; " + std::to_string(s.runs_short) + " runs (" +
           std::to_string(s.samples_short) + " samples) shorter than the minimum dropped, " +
           std::to_string(s.samples_edge) + " edge samples discarded, " + std::to_string(s.samples_transition) +
           " samples within " + fmtNum(sv.options.edge_s) + " s of a start or stop pooled in neither, " +
           std::to_string(s.samples_bridged) + " missing samples bridged, " + std::to_string(s.gaps_split) +
           " longer gaps split" +
           (s.frames_restored ? ", " + std::to_string(s.frames_restored) + " frames' shake added back" : "") + ".\n";
    }
    o += "- VIBRATION: " + std::to_string(sv.vibration_messages) + " messages (" +
         std::to_string(sv.vibration_applied) +
         " applied); VIBRATION_SMOOTHED: " + std::to_string(sv.smoothed_messages) + " (" +
         std::to_string(sv.smoothed_applied) + " applied)" +
         (sv.undecodable ? "; " + std::to_string(sv.undecodable) + " messages that did not decode, skipped" : "") +
         ".\n\n";
    if (!sv.spectrum_png.empty()) {
      o += "![" + sv.session +
           ": position PSD of the stationary markers (x + y + z, unfiltered, Welch), every column, the high-pass "
           "cut-off marked](" +
           sv.spectrum_png + ")\n\n";
    }
  }
  return o;
}

std::string text(const std::vector<SessionVibration>& sessions) {
  std::string o;
  for (const SessionVibration& sv : sessions) {
    for (const Source& s : sv.sources) {
      char b[300];
      std::snprintf(b, sizeof b, "  %s %-20s still %s mm (%lld samples), moving %s mm (%lld samples)\n",
                    sv.session.c_str(), s.name.c_str(), fmtMm(s.still.largest(), 3).c_str(),
                    static_cast<long long>(s.still.samples), fmtMm(s.moving.largest(), 3).c_str(),
                    static_cast<long long>(s.moving.samples));
      o += b;
    }
  }
  if (!o.empty()) o = "vibration (high-passed s.d., largest axis; paper: still 0.024 mm, moving up to 2.27 mm):\n" + o;
  return o;
}

nlohmann::json json(const std::vector<SessionVibration>& sessions) {
  nlohmann::json a = nlohmann::json::array();
  for (const SessionVibration& sv : sessions) {
    if (sv.markers.empty()) continue;
    const Options& p = sv.options;
    nlohmann::json j{{"session", sv.session},
                     {"log", sv.log_path},
                     {"markers", sv.markers},
                     {"rate_hz", num(sv.rate_hz)},
                     {"stationary_regex", p.stationary},
                     {"filter",
                      {{"type", "butterworth_highpass_zero_phase"},
                       {"order", p.order},
                       {"cutoff_hz", p.cutoff_hz},
                       {"edge_s", p.edge_s},
                       {"min_run_s", p.min_run_s},
                       {"max_gap_frames", p.max_gap_frames},
                       {"still_speed_mps", p.still_speed_mps}}},
                     {"paper", {{"still_m", kPaperStillM}, {"moving_up_to_m", kPaperMovingM}}},
                     {"vibration_messages", sv.vibration_messages},
                     {"vibration_applied", sv.vibration_applied},
                     {"vibration_smoothed_messages", sv.smoothed_messages},
                     {"vibration_smoothed_applied", sv.smoothed_applied},
                     {"undecodable", sv.undecodable},
                     {"spectrum_png", sv.spectrum_png}};
    j["columns"] = nlohmann::json::array();
    for (const Source& s : sv.sources) {
      j["columns"].push_back({{"name", s.name},
                              {"description", s.description},
                              {"still", axisJson(s.still)},
                              {"moving", axisJson(s.moving)},
                              {"runs", s.runs},
                              {"runs_short", s.runs_short},
                              {"samples_short", s.samples_short},
                              {"samples_edge", s.samples_edge},
                              {"samples_transition", s.samples_transition},
                              {"samples_bridged", s.samples_bridged},
                              {"gaps_split", s.gaps_split},
                              {"frames_restored", s.frames_restored}});
    }
    a.push_back(std::move(j));
  }
  return a;
}

}  // namespace mocart::eval::vibration
