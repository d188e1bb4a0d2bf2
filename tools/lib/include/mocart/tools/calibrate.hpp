// mocart-calibrate's logic: the cart's wheel geometry and the yaw gyro measured from recorded sessions (mocart LCM
// logs: ENCODERS, GYRO, optionally GROUND_TRUTH and SESSION_INFO), written as the `cart:` and `gyro:` sections of a
// session file. Every fit re-runs the estimator's own Eq. 3-5 (core/odometry.hpp) on the logged counts and rates.
//
//   loops      closed runs (CW and CCW): least-squares fit of the diameter ratio E_d and the wheelbase factor E_b that
//              close every loop (to its GROUND_TRUTH end, else to its start), keeping the mean diameter; for L x L
//              squares the UMBmark closed form (Borenstein & Feng 1996) is computed beside it as a cross-check
//   straight   distance scale: known length (or GROUND_TRUTH distance) / odometry distance; scales both diameters
//              and the separation (keeps the loops' ratio and heading rate)
//   turns      gyro scale: a closed run turns 360 deg x n (or GROUND_TRUTH's yaw change) over the bias-corrected
//              gyro angle
//   still      gyro noise from a standstill: overlapping Allan deviation, angle random walk (-1/2 line at 1 s),
//              bias instability (flat minimum / 0.664), rate random walk (+1/2 line at 3 s)
//   reference  against a reference trajectory (GROUND_TRUTH, e.g. OptiTrack): per-wheel tick scale, wheelbase and
//              gyro scale fitted to the truth's increments over the whole run (never to its end point)
//   noise      the fused filter's own figures (estimator.fused) from the same sessions: each wheel's rolling noise
//              from the straights' distance residuals, the scrubbing fraction from the loops' heading residuals,
//              the foot-speed noise from the walks' 1 s foot speeds against the calibrated encoders, and the prior
//              s.d. of each fitted parameter from the spread of its per-run values (fitNoise)
//
// A session of the wrong kind for a mode (no motion, no turns, not closed, a straight run given as a loop) is an
// InputError (exit code 3), never a silent nonsense calibration.
#pragma once

#include "mocart/core/foot_reference.hpp"
#include "mocart/core/fused.hpp"
#include "mocart/core/odometry.hpp"
#include "mocart/core/samples.hpp"

#include <cstdint>
#include <functional>
#include <string>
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
/// Reads a log; InputError if it cannot be read or has no ENCODERS. with_mocap: its MOCAP frames too.
Session readSession(const std::string& path, bool with_mocap = false);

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
/// Least-squares (Gauss-Newton) E_d, E_b closing every loop; the mean diameter is kept. InputError unless every
/// session is closed (SESSION_INFO, GROUND_TRUTH back at the start, or assume_closed) and turns at least 270 deg.
LoopFit fitLoops(const std::vector<Session>& loops, const WheelGeometry& g, bool assume_closed);
/// The UMBmark closed form: x_cw / x_ccw are the mean x return errors (true minus odometry, along the first leg) of
/// the CW and CCW runs of an L x L square, b the separation. Returns {E_d, E_b}.
std::pair<double, double> umbmark(double x_cw, double x_ccw, double side_m, double separation_m);
/// Applies E_d, E_b keeping the mean diameter (REFERENCE.md: D_R = 2 D_a/(1 + 1/E_d), D_L = 2 D_a/(1 + E_d)).
WheelGeometry applyRatio(const WheelGeometry& g, double ratio, double wheelbase);

/// Distance scale: known (or GROUND_TRUTH) length / odometry distance, averaged over the runs. length_m = 0: from
/// GROUND_TRUTH. InputError for a run that does not move (< 1 m), turns more than 20 deg, or has no known length.
/// per_run: each run's scale.
double fitDistanceScale(const std::vector<Session>& straights, const WheelGeometry& g, double length_m,
                        std::vector<double>* per_run = nullptr);
WheelGeometry applyScale(const WheelGeometry& g, double scale);

/// Gyro scale from closed runs (360 deg x the nearest whole number of turns) or GROUND_TRUTH's yaw change.
/// InputError for a run that turns less than 180 deg.
struct TurnFit {
  double scale_factor = 1.0;
  std::vector<double> per_run;  ///< each run's scale
  std::vector<int> turns;       ///< whole turns assumed (0 = from GROUND_TRUTH)
};
TurnFit fitGyroScale(const std::vector<Session>& runs, bool assume_closed);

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
/// From the gyro samples of the longest standstill (zero encoder motion). InputError for less than 100 s still.
AllanFit allanFromStandstill(const Session& s);
/// The lines: N from sigma*sqrt(tau) where the slope is -1/2 (tau <= 1 s region), K from sigma/sqrt(tau/3) where
/// the slope is +1/2 (beyond the minimum); public for the tests.
AllanFit fitAllan(std::vector<AllanPoint> points);
std::string allanCsv(const AllanFit& f);
/// Log-log PNG with the fitted lines. Throws std::runtime_error if it cannot be written.
void allanPlot(const AllanFit& f, const std::string& png_path);

/// Against a reference trajectory: per-wheel tick scale and separation fitted to GROUND_TRUTH's distance and heading
/// increments (windows of window_s, after lining up its clock: referenceLag), and the gyro scale to its heading
/// increments. When that fit is poorly determined (1 sigma of the separation or gyro scale > 2 %), the whole run's
/// totals instead: tick scale = path length / odometry distance (nominal ratio kept), separation from the net
/// heading change, gyro scale = net heading change / gyro angle (totals = true). InputError without GROUND_TRUTH,
/// motion (1 m) or turning (90 deg).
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
ReferenceFit fitReference(const std::vector<Session>& runs, const WheelGeometry& g, double window_s = 0.5);

/// The fused filter's noise figures from the sessions (estimator.fused, docs/fused.md), each from what measures it,
/// with the calibrated geometry g:
/// - roll_noise_m_per_sqrt_m from the straights (at least 3): each run's distance residual after the scale fit has
///   variance roll^2 L / 2 (two wheels averaged), so roll^2 = 2 mean(r^2 / L) n / (n - 1);
/// - scrub_fraction from the loops (at least 4): each loop's wheel-odometry heading error at its end (against
///   GROUND_TRUTH or whole turns) has variance scrub^2 W + roll^2 A / b^2, W the sum over 1 m windows of travel of
///   the encoder turn squared (the filter's own encoder-heading windows), A the wheels' travel; the loop fit's two
///   parameters are taken out (n / (n - 2));
/// - foot_speed_bias, foot_speed_bias_sd, foot_speed_noise_mps from the straights with MOCAP: 1 s means of the
///   foot-referenced speeds (the filter's foot windows: at least 20 frames, 0.2 m rolled) against the calibrated
///   encoder speed; per walk the scale error (foot / encoder - 1: heel slip), its mean and its s.d. over the walks
///   (floor 0.2 %), and the RMS residual about it;
/// - the prior s.d. of a fitted parameter (wheel_scale_sd, gyro_scale_sd, diameter_ratio_sd, separation_sd): the s.d.
/// of its
///   per-run values (one run's scatter, not the mean's standard error: conservative) or the fit's own 1 sigma,
///   never below a floor (0.1 % scale, 0.05 % gyro scale and ratio).
/// What cannot be fitted keeps the base's value; `lines` says what was fitted from what.
struct NoiseFit {
  FusedConfig fused;
  bool roll = false, scrub = false, foot = false;
  int roll_runs = 0, scrub_loops = 0, foot_windows = 0;
  std::vector<std::string> lines;
};
/// One 1 s window of foot-referenced speed against the encoders (fitFootSpeedNoise's residuals, for the tests).
struct FootWindow {
  double foot_mps = 0, encoder_mps = 0;
  int frames = 0;
};
std::vector<FootWindow> footSpeedWindows(const Session& walk, const WheelGeometry& g, const FootConfig& foot);

/// What a calibration run asks for.
struct Request {
  std::vector<std::string> loops, straights, turns, still, reference;
  double straight_length_m = 0.0;  ///< 0 = from GROUND_TRUTH
  bool assume_closed = false;      ///< loops/turns without SESSION_INFO or GROUND_TRUTH are closed
  std::string base;                ///< session file: the nominal parameters and the sections kept
  std::string allan_csv, allan_png;
  /// Called after each step with the steps done and the steps in all: every distinct session read, every fit,
  /// every session of the before/after table (for a progress line, mocart/progress.hpp).
  std::function<void(int done, int total)> on_progress;
};
struct Result {
  WheelGeometry nominal, geometry;
  GyroCalibration nominal_gyro, gyro;
  std::vector<std::string> lines;  ///< what was fitted, one line each (the file's comment header, printed)
  std::string table;               ///< before/after table (markdown)
  LoopFit loops;
  double scale = 1.0;
  TurnFit turns;
  AllanFit allan;
  ReferenceFit reference;
  FusedConfig nominal_fused;  ///< the base's estimator.fused
  NoiseFit noise;             ///< noise.fused: the fitted figures (the base's where nothing measured them)
  bool has_loops = false, has_scale = false, has_turns = false, has_allan = false, has_reference = false;
};
/// Runs every mode asked for, in the order reference, loops, straight, turns, still.
Result run(const Request& req);
/// The session file: comment header, `cart:` and `gyro:`, then the base file's other sections verbatim, with the
/// fitted figures in `estimator.fused:` (that block of the base replaced, or added).
std::string sessionYaml(const Result& r, const std::string& base_text);

/// One session's end errors with the given parameters (closed: Eq. 7 % and heading deg; straight: Eq. 6 %).
struct ErrorRow {
  std::string log, kind;
  double odom_pct = 0, gyro_pct = 0, odom_heading_deg = 0, gyro_heading_deg = 0;
};
ErrorRow sessionErrors(const Session& s, const WheelGeometry& g, const GyroCalibration& cal, bool assume_closed);

}  // namespace mocart::tools::calibrate
