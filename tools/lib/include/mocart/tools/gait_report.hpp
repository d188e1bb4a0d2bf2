// The gait of a session (mocart-eval's gait section): events and strides from its world-frame markers
// (MARKERS_WORLD_SMOOTHED, else MARKERS_WORLD) with analysis/gait.hpp, the simulation's truth from GROUND_TRUTH (its
// own stance flags and exact markers: the model's contacts, not a detector), the table, the per-session line and the
// CSV (one row per stride). docs/gait.md.
#pragma once

#include "mocart/analysis/gait.hpp"
#include "mocart/core/estimator.hpp"
#include "mocart/sim/scenario.hpp"

#include <string>
#include <vector>

namespace mocart::tools::gait_report {

/// The feet of FootConfig's defaults (the simulation's and the protocol's labels), heel first.
gait::FootLabels defaultFeet();

struct SessionGait {
  std::string session;  ///< the log's file name without .lcmlog
  std::string source;   ///< the channel the markers came from (MARKERS_WORLD_SMOOTHED or MARKERS_WORLD), "" if none
  int64_t frames = 0;
  int64_t first_us = 0;  ///< the first marker frame's instant (the CSV's times are from it), us
  std::vector<gait::GaitEvent> events;
  std::vector<gait::Stride> strides;
  gait::StrideCounters counters;
  bool has_truth = false;
  std::vector<gait::Stride> truth;  ///< the simulation's strides (GROUND_TRUTH), same definitions
  gait::StrideCounters truth_counters;
};

/// The true footfalls of a simulated session from GROUND_TRUTH: each foot's contact when its stance flag rises
/// (not at the first sample), its lift-off when it falls, its footprint the exact heel marker's median position
/// over the stance.
std::vector<gait::Footfall> truthFootfalls(const std::vector<sim::TruthSample>& truth, const gait::FootLabels& feet);

/// The gait of one session: smoothed markers if there are any, else the live ones; truth if GROUND_TRUTH is there.
SessionGait analyse(const std::string& session, const std::vector<WorldMarkers>& smoothed,
                    const std::vector<WorldMarkers>& live, const std::vector<sim::TruthSample>& truth,
                    const gait::FootLabels& feet = defaultFeet(), const gait::EventConfig& cfg = {});

/// The table (markdown): every metric, left / right / both mean, s.d., CV, and the truth's mean with the difference
/// in %; the counts below it.
std::string tableMarkdown(const SessionGait& g);
/// The header and one line per session (markdown): strides, distance, step length, stride length, cadence, speed,
/// step width, with the truth's and the difference where known.
std::string sessionsMarkdown(const std::vector<SessionGait>& sessions);
/// One line per session (plain text, mocart-eval's stdout): strides, step length and cadence with the truth's.
std::string sessionsText(const std::vector<SessionGait>& sessions);
/// One row per stride (detected; the truth's after them, source "truth"), every metric; times from first_us.
void writeCsv(const SessionGait& g, const std::string& path);

}  // namespace mocart::tools::gait_report
