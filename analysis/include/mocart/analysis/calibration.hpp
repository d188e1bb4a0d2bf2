// The calibration's math (mocart-calibrate, docs/tools.md): the cart's wheel geometry and the yaw gyro fitted to
// recorded sessions held in memory. Every fit re-runs the estimator's own Eq. 3-5 (core/odometry.hpp) on the logged
// counts and rates. The sessions are assumed to be of the right kind for each fit (closed, moving, turning, still):
// mocart-calibrate checks that first and refuses the wrong kind (mocart/tools/calibrate.hpp).
#pragma once

#include "mocart/core/foot_reference.hpp"
#include "mocart/core/fused.hpp"
#include "mocart/core/odometry.hpp"
#include "mocart/core/samples.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mocart::tools::calibrate {

struct TruthPose {
  int64_t time_us = 0;
  double x_m = 0, y_m = 0, yaw_rad = 0, distance_m = 0;
};

/// The inputs of one recorded session.
struct Session {
  std::string path;
  std::string scenario, path_kind;  ///< from SESSION_INFO ("" when absent)
  int direction = 0;                ///< +1 CW, -1 CCW, 0 open/unknown
  bool closed = false;              ///< SESSION_INFO says the path is closed
  double path_length_m = 0.0;       ///< SESSION_INFO's path length (0 = unknown)
  std::vector<EncoderSample> encoders;
  std::vector<GyroSample> gyro;
  std::vector<TruthPose> truth;   ///< yaw unwrapped
  std::vector<MocapFrame> mocap;  ///< MOCAP frames (readSession with_mocap only)
  std::string skipped;            ///< what the reader skipped (session_log::skippedReport; "" if nothing)
};

double meanOf(const std::vector<double>& v);    ///< 0 for none
double sampleSd(const std::vector<double>& v);  ///< NaN for fewer than 2
/// The file name of a path (what follows the last '/').
std::string baseName(const std::string& path);

/// Closed: SESSION_INFO says so, assume, or GROUND_TRUTH ends where it started (within 5 cm or 1 % of its path).
bool isClosed(const Session& s, bool assume);

/// Eq. 3-4 over the whole session with geometry g.
struct Replay {
  double x_m = 0, y_m = 0, yaw_rad = 0;  ///< end pose (yaw unwrapped)
  double distance_m = 0.0;               ///< signed distance travelled
  double turned_rad = 0.0;               ///< sum of |heading increments|
};
Replay replayWheels(const Session& s, const WheelGeometry& g);
/// Eq. 5 (the estimator's GyroOdometry: bias from the initial standstill, gyro scale_factor applied).
Replay replayGyro(const Session& s, const WheelGeometry& g, const GyroCalibration& cal, double min_still_s = 1.0);

/// The reference end state of a session: GROUND_TRUTH's last pose, else the start (closed) or nothing.
struct Reference {
  bool known = false;
  double x_m = 0, y_m = 0, yaw_rad = 0, length_m = 0;
};
Reference referenceEnd(const Session& s, bool assume_closed);

struct LoopFit {
  double ratio = 1.0;                        ///< E_d = D_R / D_L
  double ratio_sd = kNaN;                    ///< its 1 sigma, relative (from the residuals; NaN with under 3 loops)
  double wheelbase_sd = kNaN;                ///< E_b's 1 sigma, relative (the same)
  double wheelbase = 1.0;                    ///< E_b: new separation / old
  double rms_before_m = 0, rms_after_m = 0;  ///< RMS of the loops' end-position residuals
  bool umbmark = false;                      ///< all loops are L x L squares in both directions: closed form below
  double umb_ratio = 1.0, umb_wheelbase = 1.0;
  int loops = 0;
};
/// Least-squares (Gauss-Newton) E_d, E_b closing every loop to its reference end (referenceEnd); the mean diameter
/// is kept. With every loop an L x L square in both directions, UMBmark's closed form beside it.
LoopFit closeLoops(const std::vector<Session>& loops, const WheelGeometry& g, bool assume_closed);
/// The UMBmark closed form: x_cw / x_ccw are the mean x return errors (true minus odometry, along the first leg) of
/// the CW and CCW runs of an L x L square, b the separation. Returns {E_d, E_b}.
std::pair<double, double> umbmark(double x_cw, double x_ccw, double side_m, double separation_m);
/// Applies E_d, E_b keeping the mean diameter (REFERENCE.md: D_R = 2 D_a/(1 + 1/E_d), D_L = 2 D_a/(1 + E_d)).
WheelGeometry applyRatio(const WheelGeometry& g, double ratio, double wheelbase);

/// A straight run's true length: length_m when given (> 0), else GROUND_TRUTH's start to end; NaN if unknown.
double straightLength(const Session& s, double length_m);
WheelGeometry applyScale(const WheelGeometry& g, double scale);

/// Gyro scale from closed runs (360 deg x the nearest whole number of turns) or GROUND_TRUTH's yaw change.
struct TurnFit {
  double scale_factor = 1.0;
  std::vector<double> per_run;  ///< each run's scale
  std::vector<int> turns;       ///< whole turns assumed (0 = from GROUND_TRUTH)
};
/// One run's gyro angle and the angle it truly turned.
struct GyroTurn {
  bool bias_known = false;       ///< a standstill of 1 s at the start or the end gave the bias
  double angle_rad = 0;          ///< the bias-corrected gyro angle
  bool reference_known = false;  ///< GROUND_TRUTH, or a closed path (whole turns)
  double reference_rad = 0;      ///< the angle truly turned
  int turns = 0;                 ///< whole turns assumed (0 = from GROUND_TRUTH)
};
GyroTurn gyroTurn(const Session& s, bool assume_closed);

/// The overlapping Allan deviation of a rate series (rad/s) sampled every tau0_s, at averaging factors m.
struct AllanPoint {
  double tau_s = 0, adev = 0;
  int64_t m = 0;
};
std::vector<AllanPoint> allanDeviation(const std::vector<double>& rate, double tau0_s, const std::vector<int64_t>& m);
/// Octave-spaced factors 1, 2, 4, ... up to n / 9 (at least 9 averages of the longest cluster).
std::vector<int64_t> octaveFactors(int64_t n);
struct AllanFit {
  std::vector<AllanPoint> points;
  double arw_rad_per_sqrt_s = 0;      ///< N: the -1/2 slope line's value at tau = 1 s
  double bias_instability_radps = 0;  ///< B: the minimum / 0.664
  double tau_min_s = 0;               ///< where the minimum is
  double rrw_radps_per_sqrt_s = 0;    ///< K: the +1/2 slope line's value at tau = 3 s (0 if not seen)
  double mean_rate_radps = 0;         ///< the standstill's bias
  double duration_s = 0;
};
/// The lines: N from sigma*sqrt(tau) where the slope is -1/2 (tau <= 1 s region), K from sigma/sqrt(tau/3) where
/// the slope is +1/2 (beyond the minimum); public for the tests.
AllanFit fitAllan(std::vector<AllanPoint> points);
/// The gyro rates of the longest standstill (zero encoder motion).
struct Standstill {
  std::vector<double> rate, dt_s;
  double duration_s = 0;  ///< the sum of dt_s
};
Standstill longestStandstill(const Session& s);
/// The Allan deviation of a standstill's rates (at its median interval) and its fitted lines.
AllanFit allanOf(const Standstill& still);

/// Against a reference trajectory: per-wheel tick scale and separation fitted to GROUND_TRUTH's distance and heading
/// increments (windows of window_s, after lining up its clock: referenceLag), and the gyro scale to its heading
/// increments. When that fit is poorly determined (1 sigma of the separation or gyro scale > 2 %), the whole run's
/// totals instead: tick scale = path length / odometry distance (nominal ratio kept), separation from the net
/// heading change, gyro scale = net heading change / gyro angle (totals = true).
struct ReferenceFit {
  WheelGeometry geometry;
  double gyro_scale = 1.0;
  double turned_deg = 0, distance_m = 0;  ///< what the truth covered (how well-determined the fit is)
  double sd_left = 0, sd_right = 0, sd_separation = 0, sd_gyro_scale = 0;  ///< 1-sigma, relative (from the residuals)
  int windows = 0;
  double lag_s = 0;     ///< reference time minus robot time, found by lining up the heading increments
  bool totals = false;  ///< the windowed fit was poorly determined (1 sigma > 2 %): whole-run totals were used
};
/// The lag (s) of GROUND_TRUTH behind the sensors that best correlates its 0.5 s heading increments with the gyro's
/// (searched over +-2 s); 0 without enough data.
double referenceLag(const Session& s);
/// Each run's GROUND_TRUTH moved onto the sensors' clock by its referenceLag; returns the mean lag, s.
double alignReferences(std::vector<Session>& runs);
/// One window of the reference: encoder counts (left, right), the truth's forward distance and heading change, the
/// gyro's angle and the time it covers.
struct ReferenceWindow {
  double nl, nr, ds, dyaw, gyro, dt;
};
/// A run's windows of window_s (a gap in the truth of 3 windows ends one unused) and what the truth covered.
struct RunWindows {
  std::vector<ReferenceWindow> windows;
  double distance_m = 0, turned_rad = 0;
};
RunWindows referenceWindows(const Session& s, double window_s);
/// The fit of the (aligned) runs' windows, or the whole-run totals when the windows do not determine it.
ReferenceFit fitReferenceWindows(const std::vector<Session>& runs, const std::vector<RunWindows>& per_run,
                                 const WheelGeometry& g);

/// The noise figures from the sessions (docs/fused.md), each from what measures it, with the calibrated geometry g:
/// - the rolling noise (cart.roll_noise_m_per_sqrt_m) from the straights (at least 3): each run's distance residual
///   after the scale fit has variance roll^2 L / 2 (two wheels averaged), so roll^2 = 2 mean(r^2 / L) n / (n - 1);
/// - the scrubbing (estimator.fused.scrub_fraction) from the loops (at least 4): each loop's wheel-odometry heading
///   error at its end (against GROUND_TRUTH or whole turns) has variance scrub^2 W + roll^2 A / b^2, W the sum over
///   1 m windows of travel of the encoder turn squared (the filter's own encoder-heading windows), A the wheels'
///   travel; the loop fit's two parameters are taken out (n / (n - 2));
/// - foot speed from the straights with MOCAP: 1 s means of the foot-referenced speeds (the filter's foot windows:
///   at least 20 frames, 0.2 m rolled) against the calibrated encoder speed; per walk the scale error (foot /
///   encoder - 1: heel slip), and the residuals about it.
/// roll^2's root; NaN with fewer than 3 runs of known length (runs: how many there were).
double fitRollNoise(const std::vector<Session>& straights, const WheelGeometry& g, double length_m, int& runs);
/// scrub_fraction; NaN with fewer than 4 loops.
double fitScrubFraction(const std::vector<Session>& loops, const WheelGeometry& g, double roll, bool assume_closed);
/// One 1 s window of foot-referenced speed against the encoders.
struct FootWindow {
  double foot_mps = 0, encoder_mps = 0;
  int frames = 0;
};
std::vector<FootWindow> footSpeedWindows(const Session& walk, const WheelGeometry& g, const FootConfig& foot);
/// Each walk's foot speed scale error (foot / encoder - 1) and every window's residual about its walk's.
struct FootSpeedFit {
  std::vector<double> bias_per_walk, residuals_mps;
};
FootSpeedFit fitFootSpeed(const std::vector<Session>& walks, const WheelGeometry& g, const FootConfig& foot);

/// One session's end errors with the given parameters (closed: Eq. 7 % and heading deg; straight: Eq. 6 %).
struct ErrorRow {
  std::string log, kind;
  double odom_pct = 0, gyro_pct = 0, odom_heading_deg = 0, gyro_heading_deg = 0;
};
ErrorRow sessionErrors(const Session& s, const WheelGeometry& g, const GyroCalibration& cal, bool assume_closed);

}  // namespace mocart::tools::calibrate
