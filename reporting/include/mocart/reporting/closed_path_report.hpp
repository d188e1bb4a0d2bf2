// mocart-eval's "Closed paths" section (docs/closed_path.md): on the closed sessions with ground truth, the
// position error along the whole path before and after the end constraint (gyro -> gyro_closed, fused_smoothed ->
// fused_closed), RMS, largest and at the end, mean over sessions, the ratio against the goal (RMS down at least 3x),
// and every session the correction made worse flagged as a failure; a figure of
// one loop's trajectories and of its error along the path, before and after, per configuration (nominal, calibrated).
#pragma once

#include "mocart/analysis/evaluation.hpp"

#include <map>
#include <string>
#include <vector>

namespace mocart::eval {

/// The goal: the closed method's mean RMS at most this fraction of the unconstrained one's.
constexpr double kClosedPathGoalFactor = 3.0;

class ClosedPathReport {
 public:
  /// One session: kept if it is closed, has ground truth and a closed method's poses; the first kept session of each
  /// configuration is plotted into dir (if not empty).
  void add(const SessionData& d, const SessionResult& r, bool calibrated, const std::string& dir);
  bool empty() const { return sessions_.empty(); }
  /// The section (markdown, "## Closed paths"), "" if no session was kept.
  std::string markdown() const;
  /// The table as plain text for mocart-eval's stdout, "" if none.
  std::string text() const;
  /// The figures written, file name -> caption.
  const std::map<std::string, std::string>& figures() const { return figures_; }
  /// The section's figures as JSON text (summary.json's "closed_paths").
  std::string json() const;

  struct Row {
    std::string parameters;  ///< nominal | calibrated
    Method before, after;
    int sessions = 0;
    double rms_before_m = kNaN, max_before_m = kNaN, rms_after_m = kNaN, max_after_m = kNaN;
    double ratio = kNaN;                             ///< mean RMS before / mean RMS after
    double end_before_m = kNaN, end_after_m = kNaN;  ///< mean error at the end (the last pair) against the truth
    /// Sessions whose RMS the correction made worse: a failure (the constraint assumed what was not so).
    int worse_sessions = 0;
    bool goal_met = false;
  };
  std::vector<Row> rows() const;

 private:
  struct Session {
    std::string scenario;
    int64_t seed;
    bool calibrated;
    std::map<Method, PathErrors> errors;  ///< without `along`
  };
  std::vector<Session> sessions_;
  std::map<std::string, std::string> figures_;
  bool plotted_[2] = {false, false};
};

}  // namespace mocart::eval
