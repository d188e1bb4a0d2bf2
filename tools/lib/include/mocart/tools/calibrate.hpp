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
//   noise      from the same sessions, what calibration leaves unknown (written in cart: and gyro:): each wheel's
//              rolling noise from the straights' distance residuals and the s.d. of each fitted parameter from the
//              spread of its per-run values; and the fused filter's own figures (estimator.fused): the scrubbing
//              fraction from the loops' heading residuals, the foot-speed noise from the walks' 1 s foot speeds
//              against the calibrated encoders (fitNoise)
//
// A session of the wrong kind for a mode (no motion, no turns, not closed, a straight run given as a loop) is an
// InputError (exit code 3), never a silent nonsense calibration. The math is mocart/analysis/calibration.hpp; here
// are the sessions read, checked for their kind, fitted in turn and written out.
#pragma once

#include "mocart/analysis/calibration.hpp"
#include "mocart/core/fused.hpp"

#include <functional>
#include <string>
#include <vector>

namespace mocart::tools::calibrate {

/// Reads a log; InputError if it cannot be read or has no ENCODERS. with_mocap: its MOCAP frames too.
Session readSession(const std::string& path, bool with_mocap = false);

/// closeLoops after the checks: InputError unless every session is closed (SESSION_INFO, GROUND_TRUTH back at the
/// start, or assume_closed), moves (1 m) and turns at least 270 deg.
LoopFit fitLoops(const std::vector<Session>& loops, const WheelGeometry& g, bool assume_closed);
/// Distance scale: known (or GROUND_TRUTH) length / odometry distance, averaged over the runs. length_m = 0: from
/// GROUND_TRUTH. InputError for a run that does not move (< 1 m), turns more than 20 deg, or has no known length.
/// per_run: each run's scale.
double fitDistanceScale(const std::vector<Session>& straights, const WheelGeometry& g, double length_m,
                        std::vector<double>* per_run = nullptr);
/// Gyro scale: each run's angle truly turned over its gyro angle (gyroTurn), averaged. InputError for a run without
/// a standstill for its bias, without a known angle, or that turns less than 180 deg.
TurnFit fitGyroScale(const std::vector<Session>& runs, bool assume_closed);
/// From the gyro samples of the longest standstill (zero encoder motion). InputError for less than 100 s still.
AllanFit allanFromStandstill(const Session& s);
std::string allanCsv(const AllanFit& f);
/// The reference fit (ReferenceFit) of runs with GROUND_TRUTH, windows of window_s. InputError without
/// GROUND_TRUTH, motion (1 m) or turning (90 deg).
ReferenceFit fitReference(const std::vector<Session>& runs, const WheelGeometry& g, double window_s = 0.5);

/// The noise figures (the analysis's fitRollNoise, fitScrubFraction, fitFootSpeed), with floors: scrubbing 0.002,
/// the foot speed bias's s.d. 0.2 % (one walk's scatter); and the s.d. of a fitted parameter left after calibration
/// (cart.distance_scale_sd, gyro.scale_sd, cart.diameter_ratio_sd, cart.separation_sd): the s.d. of its per-run
/// values (one run's scatter, not the mean's standard error: conservative) or the fit's own 1 sigma, never below a
/// floor (0.1 % scale, 0.05 % gyro scale, ratio and separation). What cannot be fitted keeps the base's value;
/// `lines` says what was fitted from what.
struct NoiseFit {
  OdometryUncertainty uncertainty;  ///< the rolling noise and the s.d.s (cart:, gyro:)
  FusedConfig fused;                ///< scrubbing and the foot speed (estimator.fused:)
  bool roll = false, scrub = false, foot = false;
  int roll_runs = 0, scrub_loops = 0, foot_windows = 0;
  std::vector<std::string> lines;
};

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
  OdometryUncertainty nominal_uncertainty;  ///< the base's rolling noise and s.d.s (cart:, gyro:)
  FusedConfig nominal_fused;                ///< the base's estimator.fused
  NoiseFit noise;                           ///< the fitted figures (the base's where nothing measured them)
  bool has_loops = false, has_scale = false, has_turns = false, has_allan = false, has_reference = false;
};
/// Runs every mode asked for, in the order reference, loops, straight, turns, still.
Result run(const Request& req);
/// The session file: comment header, `cart:` and `gyro:` (with the fitted rolling noise and s.d.s), then the base
/// file's other sections verbatim, with the fitted figures in `estimator.fused:` (that block of the base replaced,
/// or added) and no key under an old name (config::movedKeys: the fit's value is under the new one).
std::string sessionYaml(const Result& r, const std::string& base_text);

}  // namespace mocart::tools::calibrate
