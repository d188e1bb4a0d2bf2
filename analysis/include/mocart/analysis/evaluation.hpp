// The paper's metrics (Eq. 6-8) per method of a session against its reference, the filter consistency, the
// grouping over many sessions and the paper's figures to compare with. Pure: a session comes in as SessionData
// (mocart/tools/eval_session.hpp reads one from a log).
#pragma once

#include "mocart/analysis/metrics.hpp"
#include "mocart/core/registry.hpp"

#include <Eigen/Core>

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mocart::eval {

struct TruthPoint {
  int64_t time_us;
  double x_m, y_m, yaw_rad, distance_m, speed_mps;
};

/// What a log holds, read once.
struct SessionData {
  std::string log_path;
  std::string scenario = "(unknown)";
  int64_t seed = -1;
  std::string path_kind;  ///< straight | rectangle | file | "" (unknown)
  int direction = 0;      ///< +1 CW, -1 CCW, 0 open
  bool closed = false;
  double path_length_m = 0.0;
  std::vector<TruthPoint> truth;
  std::map<Method, std::vector<CartPose>> poses;
  std::map<std::string, int64_t> channel_counts;
  std::map<std::string, int64_t> unknown_channels;  ///< channels that are not mocart's: skipped, counted
  int64_t undecodable = 0;
  /// Per channel, what the reader left out as implausible (non-finite values, a seq or stamp off the channel's
  /// consistent chain), with its first and last time: one line each ("GROUND_TRUTH: 12 implausible messages (...)")
  std::vector<std::string> junk;
  std::string damage;  ///< the log reader's damage report
};

struct EvalOptions {
  bool force_closed = false;       ///< treat as a closed path even without SESSION_INFO (real data)
  double straight_length_m = 0.0;  ///< known straight distance when there is no ground truth (0 = none)
};

/// How well a method's covariance describes its own error, over the associated pairs whose pose carries a
/// covariance (positive definite; the exact start's zero covariance is skipped): the fraction of them whose position
/// error lies inside the pose's 2-sigma ellipse (squared Mahalanobis distance <= 4: 86.5 % for a consistent
/// Gaussian), the median Mahalanobis distance (sigma), and the normalised estimation error squared over (x, y, yaw)
/// divided by the state dimension (NEES / 3: 1 for a consistent filter; only where the truth has a heading).
/// A reference whose stamps say only roughly when it measured (stamped on receipt after a bursty link: the MBot's
/// OptiTrack) shifts its position along its own velocity by the stamp's error: reference_timing_sd_s is how far its
/// stamps stray from a steady clock fitted to them (RMS; 0 for the simulation's exact truth), and inside_2sigma_ref
/// the same test with that uncertainty added to the pose's covariance, (v sd_t)(v sd_t)^T for the reference's own
/// velocity v. Both are reported; the first is the filter against its reference as stamped.
struct Consistency {
  int64_t pairs = 0;
  double inside_2sigma = kNaN;  ///< fraction, 0-1
  double median_sigma = kNaN;
  double nees_per_dim = kNaN;
  double reference_timing_sd_s = kNaN;
  double inside_2sigma_ref = kNaN;  ///< fraction, 0-1, with the reference's timing uncertainty
};
/// How far a reference's stamps stray from a steady clock: the RMS residual of a least-squares line through (index,
/// stamp), s. 0 for fewer than 3 samples.
double referenceTimingSd(const std::vector<TruthPoint>& truth);

struct MethodResult {
  Method method;
  bool valid = false;
  double forward_err_pct = kNaN;                                ///< Eq. 6, signed (straight paths)
  double return_err_pct = kNaN;                                 ///< Eq. 7 (closed paths)
  double heading_err_deg = kNaN;                                ///< Eq. 8, absolute (closed paths)
  double distance_err_pct = kNaN;                               ///< signed distance-travelled error
  Eigen::Vector2d end_err_m = Eigen::Vector2d::Constant(kNaN);  ///< estimated minus true end position
  double end_distance_m = kNaN;
  /// Position error along the path against GROUND_TRUTH, time-aligned as evo_ape aligns TUM files (associate()):
  /// RMS over the pairs of the 2-D distance, and that distance at the last pair (m); the number of pairs.
  double rms_position_err_m = kNaN;
  double end_point_err_m = kNaN;
  int64_t aligned_pairs = 0;
  Consistency consistency;  ///< along the path (pathErrors), for a method whose poses carry a covariance
  /// A reference without heading (GROUND_TRUTH yaw NaN, e.g. GPS) on an open path: the method's path is first
  /// rotated about the start by the angle that best fits it to the reference (least squares), and the errors above
  /// are taken at every reference point inside the method's time span with the method's poses interpolated to it
  /// (the reference is too sparse for evo's 10 ms association: GPS at 2.5 Hz); end_err_m is then set too. The angle,
  /// deg: the start heading the method implies (reference frame from the method's).
  double rotation_deg = kNaN;
};

/// evo's association of two time series (evo.core.sync.associate_trajectories, nearest time, max_diff 10 ms): the
/// series with fewer samples drives (on a tie, b: evo_ape's estimate); each of its stamps takes the other's nearest
/// stamp within max_diff_us (an earlier one on a tie), pairs may share a sample. Returns (index in a, index in b).
/// Both series sorted by time.
std::vector<std::pair<size_t, size_t>> associate(const std::vector<int64_t>& a, const std::vector<int64_t>& b,
                                                 int64_t max_diff_us = 10000);

/// The position error along the path of a method's valid poses against GROUND_TRUTH, associated as evo_ape does
/// (associate()): RMS, largest and last (end-point) 2-D distance, m; and per pair the truth's distance travelled and
/// the error (for the figure).
struct PathErrors {
  double rms_m = kNaN;
  double max_m = kNaN;
  double end_m = kNaN;  ///< at the last pair
  int64_t pairs = 0;
  std::vector<std::pair<double, double>> along;  ///< (truth distance travelled m, error m)
  Consistency consistency;                       ///< of the poses' covariance, where they carry one
};
PathErrors pathErrors(const std::vector<CartPose>& poses, const std::vector<TruthPoint>& truth);

struct SessionResult {
  std::string log_path, scenario, kind;  ///< kind: straight | closed | open
  int direction = 0;
  int64_t seed = -1;
  double true_length_m = kNaN;
  bool has_truth = false;
  bool truth_has_heading = true;  ///< false: GROUND_TRUTH yaw is NaN (no heading in the reference, e.g. GPS)
  std::vector<MethodResult> methods;
  std::string note;
};

SessionResult evaluate(const SessionData& d, const EvalOptions& opt);

/// Aggregated over sessions of one group ("straight", "closed_cw", "closed_ccw", "closed").
struct GroupStats {
  std::string group;
  int sessions = 0;
  std::map<Method, Stats> abs_forward_pct, signed_forward_pct, return_pct, heading_deg, distance_pct;
  std::map<Method, std::vector<Eigen::Vector2d>> end_errors;
};
std::vector<GroupStats> aggregate(const std::vector<SessionResult>& results);
/// The groups a session belongs to (what aggregate() groups by): straight | closed and closed_cw / closed_ccw.
std::vector<std::string> groupsOf(const SessionResult& r);

/// The paper's published figures, for the comparison table.
struct PaperFigure {
  std::string metric, group;
  Method method;
  double mean, sd;  ///< sd NaN where the paper gives none
  std::string unit;
};
const std::vector<PaperFigure>& paperFigures();

/// mocart's own targets beyond the paper: a figure whose mean must stay at or below the bound (figure.mean), measured
/// on the protocol's sessions as they are (nominal parameters) or after calibration on other sessions.
struct Target {
  PaperFigure figure;
  bool calibrated;
};
const std::vector<Target>& targets();

}  // namespace mocart::eval
