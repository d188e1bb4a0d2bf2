#include "mocart/reporting/vibration_report.hpp"

#include "mocart/reporting/format.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace mocart::eval::vibration {
namespace {

std::string fmtMm(double m, int prec) { return reporting::fixed(1e3 * m, prec); }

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
