// The human report (markdown), the machine-readable summary (JSON) and the paper-vs-mocart table.
#pragma once

#include "mocart/analysis/evaluation.hpp"
#include "mocart/analysis/real_data.hpp"
#include "mocart/reporting/vibration_report.hpp"

#include <map>
#include <string>
#include <vector>

namespace mocart::eval {

struct ReportInput {
  std::string title = "mocart evaluation";
  std::vector<SessionResult> live;      ///< sessions recorded live through the multi-process pipeline
  std::vector<SessionResult> protocol;  ///< the protocol's sessions (aggregated, compared with the paper)
  std::vector<std::string> plots;       ///< PNG file names (relative to the report folder) to show
  /// A caption per PNG file name (plots without one get report_figures::captionFor's); every PNG in the folder is
  /// linked from the report and listed in its "Figures" index (mocart/reporting/report_figures.hpp).
  std::map<std::string, std::string> captions;
  std::vector<std::string> notes;  ///< damage reports, skipped channels, ...
  /// The protocol's sessions again, processed with a calibrated session file (mocart-calibrate on other sessions):
  /// a second column beside the paper's table; calibration says what it was calibrated from.
  std::vector<SessionResult> calibrated;
  std::string calibration;
  /// Figures on real recordings (../shared/data), one section per kind of data; empty = not asked for.
  std::vector<tools::real_data::Section> real_data;
  std::string real_data_dir;  ///< where they were read from
  /// The gait section (mocart/tools/gait_report.hpp: table, plots, one line per session, CSVs), markdown; "" = none.
  std::string gait_markdown;
  std::string gait_text;  ///< one line per session with world markers (printed by mocart-eval), "" = none
  /// The closed-path section (closed_path_report.hpp: before/after the end constraint), markdown; "" = none.
  std::string closed_path_markdown;
  std::string closed_path_text;  ///< its table as plain text (printed by mocart-eval), "" = none
  std::string closed_path_json;  ///< its rows as JSON text (summary.json's "closed_paths"), "" = none
  /// The vibration section: every session (live and protocol) with stationary markers (vibration_report.hpp).
  std::vector<vibration::SessionVibration> vibration;
};

/// The paper-vs-mocart table as plain text (for the terminal).
std::string paperTable(const std::vector<GroupStats>& groups);
/// The same table with a column after calibration (the calibrated sessions' groups).
std::string calibratedTable(const std::vector<GroupStats>& nominal, const std::vector<GroupStats>& calibrated);
/// mocart's targets beyond the paper (targets()) against the nominal and calibrated sessions' groups, as plain text.
std::string targetsTable(const std::vector<GroupStats>& nominal, const std::vector<GroupStats>& calibrated);
/// Filter consistency of every method whose poses carry a covariance, over a set of sessions (one row per method:
/// the sessions, the mean fraction of the path inside the pose's 2-sigma ellipse, the median Mahalanobis distance,
/// the mean NEES / 3). as_markdown: a table with a header; else plain text lines.
std::string consistencyTable(const std::vector<SessionResult>& rs, const std::string& parameters, bool as_markdown);
void writeMarkdown(const ReportInput& in, const std::string& path);
void writeJson(const ReportInput& in, const std::string& path);

}  // namespace mocart::eval
