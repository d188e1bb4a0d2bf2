// Markers fixed in the world: fiducials at surveyed ground positions (absolute fixes of the cart pose), stationary
// markers that are not surveyed (references for the cameras' vibration), and what the cart's cameras can see.
// Positions are in the session's world frame: the cart's pose at the session start (x forward, y left, z up from
// the floor), m. docs/fiducials.md.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace mocart {

struct FixedMarker {
  std::string label;
  Eigen::Vector3d world_m = Eigen::Vector3d::Zero();
};

/// The part of the cart frame the cameras see: a box ahead of the cart (x forward, y left, z up), m.
struct MocapView {
  double min_x_m = 0.4;       ///< nearest point ahead of the cart origin that is in view, m
  double max_x_m = 5.0;       ///< furthest, m
  double half_width_m = 1.5;  ///< |y| in view, m
  double max_z_m = 2.5;       ///< highest, m (from the floor)
  bool contains(const Eigen::Vector3d& p_cart) const {
    return p_cart.x() >= min_x_m && p_cart.x() <= max_x_m && std::abs(p_cart.y()) <= half_width_m &&
           p_cart.z() <= max_z_m;
  }
};

/// The session file's `fiducials:` section.
struct FiducialConfig {
  std::vector<FixedMarker> markers;  ///< the survey (fiducials.survey_file: CSV label,x_m,y_m,z_m)
  double position_sd_m = 0.002;      ///< s.d. of a surveyed position (survey and marker placement), m
  double gate_sigma = 3.0;           ///< a fix whose innovation is beyond this many s.d. is an outlier: counted, unused
  double min_interval_s = 0.2;       ///< one fix per fiducial marker at most this often, s
  bool use_fixes = true;             ///< the fused filter (and so its smoother) takes them as absolute fixes
  /// Where a fiducial can be seen at all: one seen where the estimate says it cannot be is an outlier.
  MocapView view;
  double view_margin_m = 0.5;  ///< slack on every side of that box for the estimate's error, m
  /// The cameras' shake, the same vector on every marker of a frame (the paper's moving s.d.), m: in the fixes' noise.
  double shake_sd_m = 2.27e-3;
};

/// `estimator.vibration:`: the cameras' common-mode shake, estimated from stationary markers in view and removed.
struct VibrationConfig {
  bool enabled = true;  ///< remove it from the frames the methods see and from MARKERS_WORLD (and _SMOOTHED)
  /// Markers known to stand still that are not surveyed (e.g. an object on the floor); every fiducial is one too.
  std::vector<std::string> stationary_labels;
  double highpass_s = 0.5;  ///< live: a reference's motion faster than this time constant is vibration, s
  int min_references = 1;   ///< reference markers in view needed for an estimate
};

/// `estimator.closed_path:`: spreading a closed path's end error over the path (offline, at the end of a session).
struct ClosedPathConfig {
  std::string mode = "auto";    ///< auto (SESSION_INFO says closed, or detected) | closed | open
  double position_sd_m = 0.02;  ///< how exactly the cart is put back on its start mark, m
  double heading_sd_deg = 1.0;  ///< how exactly it is turned back to its start heading, deg
  /// Whether the end heading is constrained too: same (the cart is turned back to its start heading, plus whole
  /// turns) | free (position only) | auto: same when the method's net turn is within heading_gate_sigma of a whole
  /// number of turns (its own heading s.d. at the end and heading_sd_deg), free otherwise.
  std::string heading = "auto";
  double heading_gate_sigma = 3.0;      ///< auto: how many s.d. from a whole number of turns still counts as one
  double detect_radius_m = 1.0;         ///< auto, no SESSION_INFO: the end is this close to the start ...
  double detect_min_distance_m = 10.0;  ///< ... after at least this much travel, and the cart stands still
  double detect_still_s = 1.0;          ///< ... for at least this long at the end, s
  /// Not a key: what the session says (SESSION_INFO.closed), set by mocart-offline from the log; nullopt = no
  /// SESSION_INFO (auto then detects). docs/closed_path.md.
  std::optional<bool> session_closed;
};

/// A survey: CSV rows label,x_m,y_m,z_m; a header line, blank lines and # comments are allowed. Throws
/// std::invalid_argument naming the line (1-based) and what was expected; a label listed twice is an error.
std::vector<FixedMarker> parseSurvey(const std::string& text);
/// The CSV parseSurvey reads (with a header line).
std::string formatSurvey(const std::vector<FixedMarker>& markers);

}  // namespace mocart
