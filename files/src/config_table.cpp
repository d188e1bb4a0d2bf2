// The table of the session file's parameters (config_table.hpp): each key once. The order is the loader's and the
// docs'. A key's default is not here: it is the value of a default-constructed SessionConfig.
#include "mocart/config_table.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>

namespace mocart::config {

namespace {

// Where a key's value lives: a member of the SessionConfig.
#define MOCART_AT(member) \
  [](SessionConfig & c) -> auto& { return c.member; }

Param number(std::string key, double lo, double hi, std::string unit, Accessor at, std::string doc,
             bool lo_open = false) {
  Param p;
  p.key = std::move(key), p.kind = Kind::kNumber, p.unit = std::move(unit);
  p.lo = lo, p.hi = hi, p.lo_open = lo_open, p.at = std::move(at), p.doc = std::move(doc);
  return p;
}
/// A number in (0, hi].
Param positive(std::string key, double hi, std::string unit, Accessor at, std::string doc) {
  return number(std::move(key), 0.0, hi, std::move(unit), std::move(at), std::move(doc), true);
}
/// A number in [0, hi].
Param nonneg(std::string key, double hi, std::string unit, Accessor at, std::string doc) {
  return number(std::move(key), 0.0, hi, std::move(unit), std::move(at), std::move(doc));
}
Param integer(std::string key, int lo, int hi, Accessor at, std::string doc, std::string doc_unit = "") {
  Param p;
  p.key = std::move(key), p.kind = Kind::kInteger, p.unit = "integer";
  p.lo = lo, p.hi = hi, p.at = std::move(at), p.doc = std::move(doc), p.doc_unit = std::move(doc_unit);
  return p;
}
Param of(Kind kind, std::string key, Accessor at, std::string doc) {
  Param p;
  p.key = std::move(key), p.kind = kind;
  p.at = std::move(at), p.doc = std::move(doc);
  return p;
}
Param choice(std::string key, std::vector<std::string> choices, Accessor at, std::string doc) {
  Param p = of(Kind::kChoice, std::move(key), std::move(at), std::move(doc));
  p.choices = std::move(choices);
  return p;
}
Param textList(std::string key, Accessor at, std::string doc, bool allow_empty = false) {
  Param p = of(Kind::kTextList, std::move(key), std::move(at), std::move(doc));
  p.allow_empty = allow_empty;
  return p;
}
Param numList(std::string key, double lo, double hi, std::string unit, std::string names, Accessor at,
              std::string doc) {
  Param p = of(Kind::kNumList, std::move(key), std::move(at), std::move(doc));
  p.unit = std::move(unit), p.lo = lo, p.hi = hi, p.length = 3, p.element_names = std::move(names);
  return p;
}
Param checked(Param p, Check check, std::string rule) {
  p.check = check;
  p.rule = std::move(rule);
  return p;
}

std::string phaseWhy(double rate_hz, double phase_s) {
  if (phase_s < 1.0 / rate_hz) return "";
  std::ostringstream os;
  os << "expected 0 <= phase_s < 1/rate_hz = " << 1.0 / rate_hz << " s (one period), got " << phase_s;
  return os.str();
}
std::string signWhy(double sign) { return sign == 1 || sign == -1 ? "" : "expected +1 or -1"; }

/// The keys of a wheel geometry (`cart`, `sim.cart`).
void cartKeys(std::vector<Param>& t, const std::string& s, std::function<WheelGeometry&(SessionConfig&)> g) {
  t.push_back(positive(
      s + ".left_wheel_diameter_m", 5, "m", [g](SessionConfig& c) -> double& { return g(c).left_diameter_m; },
      "diameter of the left (rear) wheel (the default is 8 in)."));
  t.push_back(positive(
      s + ".right_wheel_diameter_m", 5, "m", [g](SessionConfig& c) -> double& { return g(c).right_diameter_m; },
      "diameter of the right (rear) wheel."));
  t.push_back(positive(
      s + ".counts_per_rev", 1e8, "ticks per revolution",
      [g](SessionConfig& c) -> double& { return g(c).counts_per_rev; },
      "encoder ticks per wheel revolution after quadrature."));
  t.push_back(positive(
      s + ".wheel_separation_m", 10, "m", [g](SessionConfig& c) -> double& { return g(c).separation_m; },
      "distance between the (rear) wheels' contact lines."));
}

/// The keys of the cameras' view box (`fiducials`, `sim.scene`).
void viewKeys(std::vector<Param>& t, const std::string& s, std::function<MocapView&(SessionConfig&)> v,
              Check max_x_check) {
  t.push_back(number(
      s + ".view_min_x_m", -100, 100, "m", [v](SessionConfig& c) -> double& { return v(c).min_x_m; },
      "the cameras' view in the cart frame: its nearest point ahead of the cart origin."));
  t.push_back(
      checked(number(
                  s + ".view_max_x_m", -100, 100, "m", [v](SessionConfig& c) -> double& { return v(c).max_x_m; },
                  "the view's furthest point ahead."),
              max_x_check, "more than `view_min_x_m`"));
  t.push_back(positive(
      s + ".view_half_width_m", 100, "m", [v](SessionConfig& c) -> double& { return v(c).half_width_m; },
      "the view's half width, |y|."));
  t.push_back(number(
      s + ".view_max_z_m", -100, 100, "m", [v](SessionConfig& c) -> double& { return v(c).max_z_m; },
      "the view's highest point (from the floor)."));
}

void cartSectionKeys(std::vector<Param>& t) {
  // ---- cart, gyro
  cartKeys(t, "cart", MOCART_AT(estimator.wheels));
  // What calibration leaves unknown about the cart: the estimator's alone (not in sim.cart, whose truth is exact).
  t.push_back(nonneg("cart.roll_noise_m_per_sqrt_m", 1, "m/sqrt(m)",
                     MOCART_AT(estimator.uncertainty.roll_noise_m_per_sqrt_m),
                     "random rolling error of each wheel (conservative; `mocart-calibrate --straight` fits it). The "
                     "fused filter's process noise and the gyro track's closed-path model."));
  t.push_back(nonneg("cart.distance_scale_sd", 0.5, "fraction", MOCART_AT(estimator.uncertainty.distance_scale_sd),
                     "s.d. of the distance scale error left after the diameters above (conservative): the prior of "
                     "the fused filter's wheel scale state and of the gyro track's."));
  t.push_back(nonneg("cart.diameter_ratio_sd", 0.5, "fraction", MOCART_AT(estimator.uncertainty.diameter_ratio_sd),
                     "s.d. of the wheel diameter ratio error left after the diameters above (conservative): the "
                     "encoder heading's drift per metre, which the fused filter estimates so that it is not taken "
                     "for gyro bias."));
  t.push_back(nonneg("cart.separation_sd", 0.5, "fraction", MOCART_AT(estimator.uncertainty.separation_sd),
                     "s.d. of the wheel separation's error left after `wheel_separation_m` (conservative): the "
                     "encoder heading's scale error, which the fused filter estimates so that the encoders' turn "
                     "does not pull the gyro scale."));
}

void gyroKeys(std::vector<Param>& t) {
  t.push_back(number("gyro.scale_factor", 0.5, 2.0, "true rate / (measured rate - bias)",
                     MOCART_AT(estimator.gyro.scale_factor),
                     "true rate = `scale_factor` x (measured rate - bias). The gyro-enhanced odometry (Eq. 5) and "
                     "every method that integrates the gyro apply it."));
  t.push_back(
      positive("gyro.arw_rad_per_sqrt_s", 1.0, "rad/sqrt(s)", MOCART_AT(estimator.gyro.arw_rad_per_sqrt_s),
               "angle random walk (white rate noise): a filter's process noise. Conservative (a MEMS gyro "
               "nobody has measured); `mocart-calibrate --still` fits it from a standstill's Allan deviation."));
  t.push_back(positive(
      "gyro.rate_random_walk_radps_per_sqrt_s", 1.0, "rad/s/sqrt(s)",
      MOCART_AT(estimator.gyro.rate_random_walk_radps_per_sqrt_s),
      "random walk of the bias (conservative; fitted by `mocart-calibrate --still`). Not larger: a bias the filter "
      "believes to wander fast is pulled by the encoders' heading, which on a skid-steer robot is poor (the Husky "
      "bag, docs/real_data.md: fused RMS 15.7 m against GPS at 1e-4, 10.4 m at 4e-5)."));
  t.push_back(positive("gyro.turn_on_bias_sd_radps", 1.0, "rad/s", MOCART_AT(estimator.gyro.turn_on_bias_sd_radps),
                       "s.d. of the bias before the first standstill has measured it."));
  t.push_back(nonneg("gyro.scale_sd", 0.5, "fraction", MOCART_AT(estimator.uncertainty.gyro_scale_sd),
                     "s.d. of the gyro scale error left after `scale_factor` (conservative; `mocart-calibrate` fits "
                     "it): the prior of the fused filter's gyro scale state and of the gyro track's."));
}

void estimatorTopKeys(std::vector<Param>& t) {
  // ---- estimator
  t.push_back(of(Kind::kMethod, "estimator.markers_method", MOCART_AT(estimator.markers_method),
                 "which pose places the markers on `MARKERS_WORLD`: `fused`, `gyro`, `odom`, `foot`, `foot_raw`; "
                 "mocart-offline places them with its smoothed variant (`fused_smoothed`) on "
                 "`MARKERS_WORLD_SMOOTHED`. The smoothed and closed-path methods (`gyro_closed`, `fused_closed`) "
                 "themselves exist only at the end of a recorded session, so naming one here is an error."));
  t.push_back(positive("estimator.stale_timeout_s", 3600, "s", MOCART_AT(estimator.stale_timeout_s),
                       "an input silent this long is marked in `stale_inputs` of every pose of a method that uses it "
                       "(a method's poses flag only its own inputs: odom's only the encoders)."));
  t.push_back(nonneg(
      "estimator.reorder_window_s", 60, "s", MOCART_AT(estimator.reorder_window_s),
      "how long a method's input may wait for a lagging or lost input *of that method* before it is processed anyway "
      "(docs/processes.md, Time order: odom waits for nothing, foot for nothing, gyro for the gyro up to each encoder "
      "instant, fused for all three). Larger tolerates more network jitter; it is also the extra latency of that "
      "method's poses when one of its sensors dies. An input arriving after its method passed its instant is used at "
      "once (counted `late_processed_<input>`). The window is input time: a live estimator fed by simulated drivers "
      "at `--speed X` is started with `--speed X` (mocart-session and the cart drill do) and stretches it by X, so it "
      "allows the same wall-clock delay as at the real rate."));
  t.push_back(nonneg(
      "estimator.period_margin", 1, "fraction of a stream's shortest recent interval",
      MOCART_AT(estimator.period_margin),
      "a stream with a steady rate is known complete up to its shortest recent interval (of the last 8) after its "
      "last message, less this fraction of that interval: the jitter allowed in its stamps. So a method does not wait "
      "for the *next* gyro or mocap message to know none came in between. 1 turns the prediction off (wait for the "
      "next message). A message that comes sooner than predicted is late (`late_processed_<input>`)."));
  t.push_back(nonneg("estimator.gyro_min_still_s", 3600, "s", MOCART_AT(estimator.gyro_bias.min_still_s),
                     "the initial standstill needed for the gyro bias estimate."));
  t.push_back(positive(
      "estimator.checkpoint_interval_s", 3600, "s", MOCART_AT(estimator.checkpoint_interval_s),
      "with `mocart-estimator --checkpoint FILE` (or `MOCART_STATE_DIR` set), the estimator's state is written to "
      "FILE every this much *input* time, at the first moment after it when no method waits on a held input (at most "
      "twice this; the stamps of the inputs it processed, not the wall clock: no input, nothing new to persist). A "
      "crash loses at most this much of the state; the distance across the gap is still exact (cumulative encoder "
      "counts). docs/processes.md, Estimator."));
  t.push_back(positive("estimator.resume_max_gap_s", 86400, "s", MOCART_AT(estimator.resume_max_gap_s),
                       "a restarted estimator resumes its checkpoint only if its first input comes at most this long "
                       "after the checkpoint's newest input (and continues its sequence numbers); otherwise it starts "
                       "fresh."));
  t.push_back(of(Kind::kInputs, "estimator.inputs", MOCART_AT(estimator.expected),
                 "the inputs to wait for when time-ordering (of encoders, gyro, mocap); drop one the cart does not "
                 "have."));
}

void estimatorFootKeys(std::vector<Param>& t) {
  // estimator.foot
  t.push_back(textList("estimator.foot.left_markers", MOCART_AT(estimator.foot.left_markers),
                       "labels of the left foot's markers (heel, instep, toe by default)."));
  t.push_back(textList("estimator.foot.right_markers", MOCART_AT(estimator.foot.right_markers),
                       "labels of the right foot's markers."));
  t.push_back(positive("estimator.foot.stance_max_height_m", 2, "m", MOCART_AT(estimator.foot.stance_max_height_m),
                       "a foot whose lowest visible marker is higher than this above the floor is in swing. Set it "
                       "from a standing trial: the lowest marker's height plus 2-3 cm."));
  t.push_back(nonneg("estimator.foot.switch_margin_m", 1, "m", MOCART_AT(estimator.foot.switch_margin_m),
                     "hysteresis: the other foot must be lower by this much to become the stance foot."));
  t.push_back(nonneg("estimator.foot.double_support_dz_m", 1, "m", MOCART_AT(estimator.foot.double_support_dz_m),
                     "both grounded feet within this height: the filter uses both."));
  t.push_back(positive("estimator.foot.max_frame_gap_s", 3600, "s", MOCART_AT(estimator.foot.max_frame_gap_s),
                       "a longer gap between frames restarts the differencing."));
  t.push_back(nonneg("estimator.foot.occlusion_hold_s", 3600, "s", MOCART_AT(estimator.foot.occlusion_hold_s),
                     "an occluded stance foot keeps its role this long (the other foot being the only one seen does "
                     "not make it the stance foot)."));
  t.push_back(integer("estimator.foot.max_consecutive_rejects", 1, 1000000,
                      MOCART_AT(estimator.foot.max_consecutive_rejects),
                      "gated measurements in a row before the filter re-acquires (its speed is reset to the stance "
                      "foot's measurement)."));
  t.push_back(integer("estimator.foot.trust_after_accepted", 0, 1000000, MOCART_AT(estimator.foot.trust_after_accepted),
                      "measurements the filter must have accepted before it may overrule the height-based stance "
                      "decision (when only the other grounded foot agrees with it)."));
  t.push_back(nonneg("estimator.foot.settle_s", 10, "s", MOCART_AT(estimator.foot.settle_s),
                     "a foot that has just landed is not planted yet (heel-strike transient, the landing foot still "
                     "sliding): its speed is not a measurement for this long after it became grounded ..."));
  t.push_back(nonneg("estimator.foot.settle_stance_fraction", 1, "fraction of the previous stance",
                     MOCART_AT(estimator.foot.settle_stance_fraction),
                     "... or for this fraction of that foot's previous stance, if shorter (a running stance lasts "
                     "about 0.25 s)."));
  t.push_back(nonneg("estimator.foot.flight_settle_stance_fraction", 1, "fraction of the previous stance",
                     MOCART_AT(estimator.foot.flight_settle_stance_fraction),
                     "the fraction instead for a foot that lands after a flight phase (the other foot lifted off "
                     "before it touched down: running); its landing is over in about the first third of its stance."));
  t.push_back(nonneg("estimator.foot.roll_sd_gain", 100, "s.d. per m/s of marker speed spread",
                     MOCART_AT(estimator.foot.roll_sd_gain),
                     "a rolling foot (heel strike, heel rise) is not flat: the spread of its markers' velocities (the "
                     "largest 3-D difference from the contact marker's), times this, is added in quadrature to the "
                     "measurement s.d."));
  t.push_back(positive("estimator.foot.roll_max_spread_mps", 100, "m/s", MOCART_AT(estimator.foot.roll_max_spread_mps),
                       "a spread larger than both this and `roll_max_spread_speed_fraction` of the speed the foot "
                       "measures is no measurement at all ..."));
  t.push_back(nonneg("estimator.foot.roll_max_spread_speed_fraction", 10, "of the foot's speed",
                     MOCART_AT(estimator.foot.roll_max_spread_speed_fraction),
                     "... (dimensionless; by default a tenth of the speed: the foot turns faster in a faster gait's "
                     "shorter stance)."));
  t.push_back(positive("estimator.foot.lift_margin_m", 1, "m", MOCART_AT(estimator.foot.lift_margin_m),
                       "a foot whose lowest marker is this far above its own planted height is lifting off."));
  t.push_back(integer("estimator.foot.init_measurements", 1, 10000, MOCART_AT(estimator.foot.init_measurements),
                      "the filter starts on this many successive planted measurements of one foot whose s.d. is "
                      "below `init_spread_mps` (a standstill, or walking from the first frame: no standstill is "
                      "needed). Until then its distance is the raw leap-frog's."));
  t.push_back(positive("estimator.foot.init_spread_mps", 100, "m/s", MOCART_AT(estimator.foot.init_spread_mps),
                       "the spread below which those measurements agree."));
  t.push_back(positive("estimator.foot.kalman.accel_noise_mps2", 100, "m/s^2",
                       MOCART_AT(estimator.foot.kalman.accel_noise_mps2),
                       "process noise (s.d. of the white acceleration); larger follows speed changes faster, smooths "
                       "less."));
  t.push_back(positive("estimator.foot.kalman.speed_meas_noise_mps", 100, "m/s",
                       MOCART_AT(estimator.foot.kalman.speed_meas_noise_mps),
                       "s.d. of one foot-speed measurement (vibration / frame interval)."));
  t.push_back(positive("estimator.foot.kalman.gate_sigma", 100, "standard deviations",
                       MOCART_AT(estimator.foot.kalman.gate_sigma),
                       "innovation gate; heel-strike transients beyond it are rejected."));
  t.push_back(positive("estimator.foot.kalman.initial_speed_sd_mps", 100, "m/s",
                       MOCART_AT(estimator.foot.kalman.initial_speed_sd_mps),
                       "s.d. of the initial speed: the cart starts still."));
}

void estimatorFusedGateLimitsVibrationKeys(std::vector<Param>& t) {
  // estimator.fused
  t.push_back(nonneg("estimator.fused.scrub_fraction", 1, "fraction", MOCART_AT(estimator.fused.scrub_fraction),
                     "s.d. of the encoder heading's fractional error in turns (scrubbing)."));
  t.push_back(positive("estimator.fused.foot_speed_noise_mps", 100, "m/s",
                       MOCART_AT(estimator.fused.foot_speed_noise_mps),
                       "s.d. of a 1 s mean of foot-referenced speeds about their bias."));
  t.push_back(number("estimator.fused.foot_speed_bias", -0.5, 0.5, "fraction",
                     MOCART_AT(estimator.fused.foot_speed_bias),
                     "the prior mean of the foot speed's own scale error (heel-strike slip reads the cart slow: "
                     "< 0; state 7 of the filter; mocart-calibrate fits it)."));
  t.push_back(nonneg("estimator.fused.foot_speed_bias_sd", 0.5, "fraction",
                     MOCART_AT(estimator.fused.foot_speed_bias_sd),
                     "the prior s.d. of that scale error, so that the foot speeds cannot pull the wheel scale further "
                     "than it allows (conservative: the paper's raw foot method read 3.8 % short)."));
  t.push_back(positive("estimator.fused.zupt_still_s", 3600, "s", MOCART_AT(estimator.fused.zupt_still_s),
                       "encoders still this long start zero-velocity updates (gyro bias), at every stop."));
  // estimator.gate
  t.push_back(positive("estimator.gate.max_lead_s", 3600, "s", MOCART_AT(estimator.gate.max_lead_s),
                       "a message whose stamp is further ahead of the newest admitted input (any input) is held by the "
                       "input gate until it is confirmed or dropped (docs/processes.md, estimator)."));
  t.push_back(positive("estimator.gate.max_lag_s", 3600, "s", MOCART_AT(estimator.gate.max_lag_s),
                       "the same, behind the newest admitted input."));
  t.push_back(integer("estimator.gate.max_seq_jump", 1, 100000000, MOCART_AT(estimator.gate.max_seq_jump),
                      "a larger step of an input's sequence number, forward or back, is a new numbering (a sensor "
                      "restart) that must be confirmed.",
                      "messages"));
  t.push_back(integer("estimator.gate.confirm_samples", 1, 1000, MOCART_AT(estimator.gate.confirm_samples),
                      "consistent messages in a row that establish an input, or a new numbering."));
  t.push_back(integer("estimator.gate.max_warmup_seq_step", 1, 100000000, MOCART_AT(estimator.gate.max_warmup_seq_step),
                      "while an input is being established, each sequence step is 1 to this many messages (a real "
                      "stream's first messages are consecutive; a larger step starts another candidate).",
                      "messages"));
  // estimator.limits
  t.push_back(positive("estimator.limits.max_speed_mps", 1000, "m/s", MOCART_AT(estimator.limits.max_speed_mps),
                       "encoder counts that imply a faster wheel are a bad value."));
  t.push_back(positive("estimator.limits.max_yaw_rate_radps", 1000, "rad/s",
                       MOCART_AT(estimator.limits.max_yaw_rate_radps), "a faster gyro reading is a bad value."));
  t.push_back(positive("estimator.limits.max_marker_range_m", 1e6, "m", MOCART_AT(estimator.limits.max_marker_range_m),
                       "a marker further from the cart origin is treated as not seen."));
  t.push_back(integer("estimator.limits.rebase_after", 1, 1000, MOCART_AT(estimator.limits.rebase_after),
                      "implausible encoder steps in a row that agree with each other: the counter was reset without a "
                      "flag, and odometry carries on from the new counts."));
  // estimator.vibration
  t.push_back(of(Kind::kFlag, "estimator.vibration.enabled", MOCART_AT(estimator.vibration.enabled),
                 "remove the shake from the frames the methods see, from `MARKERS_WORLD` and (two-sided) from "
                 "`MARKERS_WORLD_SMOOTHED`."));
  t.push_back(textList("estimator.vibration.stationary_labels", MOCART_AT(estimator.vibration.stationary_labels),
                       "labels of markers that stand still but are not surveyed (every fiducial of `fiducials` is a "
                       "reference too).",
                       true));
  t.push_back(positive("estimator.vibration.highpass_s", 100, "s", MOCART_AT(estimator.vibration.highpass_s),
                       "live, a reference's motion faster than this time constant is shake."));
  t.push_back(integer("estimator.vibration.min_references", 1, 1000, MOCART_AT(estimator.vibration.min_references),
                      "reference markers in view needed for an estimate."));
}

void estimatorClosedPathKeys(std::vector<Param>& t) {
  // estimator.closed_path
  t.push_back(choice("estimator.closed_path.mode", {"auto", "closed", "open"}, MOCART_AT(estimator.closed_path.mode),
                     "`closed` always, `open` never, `auto` as SESSION_INFO's `closed` says or, without SESSION_INFO, "
                     "detected (the `detect_*` keys)."));
  t.push_back(positive("estimator.closed_path.position_sd_m", 100, "m", MOCART_AT(estimator.closed_path.position_sd_m),
                       "how exactly the cart is put back on its start mark (the end constraint's noise)."));
  t.push_back(positive("estimator.closed_path.heading_sd_deg", 180, "deg",
                       MOCART_AT(estimator.closed_path.heading_sd_deg),
                       "how exactly it is turned back to its start heading (the end constraint's noise)."));
  t.push_back(choice("estimator.closed_path.heading", {"auto", "same", "free"},
                     MOCART_AT(estimator.closed_path.heading),
                     "whether the end heading is constrained too: `same` (the cart is turned back to its start "
                     "heading, plus whole turns), `free` (position only), `auto` same when the method's net turn is "
                     "within `heading_gate_sigma` of a whole number of turns, the s.d. being the method's own heading "
                     "s.d. at the end with `heading_sd_deg`, free otherwise."));
  t.push_back(positive("estimator.closed_path.heading_gate_sigma", 100, "standard deviations",
                       MOCART_AT(estimator.closed_path.heading_gate_sigma),
                       "`heading: auto`: a net turn this close to whole turns constrains the heading."));
  t.push_back(positive("estimator.closed_path.detect_radius_m", 1000, "m",
                       MOCART_AT(estimator.closed_path.detect_radius_m),
                       "detection of a closed path (`mode: auto` without SESSION_INFO): the end within this of the "
                       "start ..."));
  t.push_back(nonneg("estimator.closed_path.detect_min_distance_m", 1e6, "m",
                     MOCART_AT(estimator.closed_path.detect_min_distance_m), "... after this much rolled ..."));
  t.push_back(nonneg("estimator.closed_path.detect_still_s", 3600, "s", MOCART_AT(estimator.closed_path.detect_still_s),
                     "... standing still for this long at the end."));
}

void fiducialsKeys(std::vector<Param>& t) {
  // ---- fiducials
  t.push_back(of(Kind::kSurvey, "fiducials.survey_file", MOCART_AT(estimator.fiducials.markers),
                 "the surveyed positions (\"\" = none), CSV `label,x_m,y_m,z_m` in the session's world frame (the "
                 "cart's pose at the start), relative to the session file; errors name `fiducials.survey_file`, the "
                 "path and the line (docs/scene.md has the simulated labels)."));
  t.push_back(positive("fiducials.position_sd_m", 10, "m", MOCART_AT(estimator.fiducials.position_sd_m),
                       "s.d. of a surveyed position (survey and placement): the fix's noise per marker."));
  t.push_back(positive("fiducials.gate_sigma", 100, "standard deviations", MOCART_AT(estimator.fiducials.gate_sigma),
                       "a fix whose innovation is beyond this many s.d. (its 2-D equivalent) is an outlier: counted "
                       "(`fused_fiducial_outliers`), not used."));
  t.push_back(nonneg("fiducials.min_interval_s", 3600, "s", MOCART_AT(estimator.fiducials.min_interval_s),
                     "one fix round per fiducial at most this often (the shake's correlation)."));
  t.push_back(of(Kind::kFlag, "fiducials.use_fixes", MOCART_AT(estimator.fiducials.use_fixes),
                 "the fused filter (and so its smoother) takes them as absolute fixes."));
  viewKeys(t, "fiducials", MOCART_AT(estimator.fiducials.view), [](const SessionConfig& c) -> std::string {
    const MocapView& v = c.estimator.fiducials.view;
    return v.max_x_m > v.min_x_m ? "" : "expected more than view_min_x_m";
  });
  t.push_back(nonneg("fiducials.view_margin_m", 100, "m", MOCART_AT(estimator.fiducials.view_margin_m),
                     "a fiducial the estimate places further than this outside the view box is counted "
                     "(`fused_fiducial_unseeable`) and not used."));
  t.push_back(nonneg("fiducials.shake_sd_m", 10, "m", MOCART_AT(estimator.fiducials.shake_sd_m),
                     "the cameras' shake shared by every marker of a frame (the fused filter's common fix noise, "
                     "docs/fiducials.md); with `estimator.vibration` removing it, what is left (about 0.0005 m)."));
}

void simPathMotionGaitKeys(std::vector<Param>& t) {
  // ---- sim
  t.push_back(positive("sim.truth_rate_hz", 1000, "Hz", MOCART_AT(sim.truth_rate_hz), "rate of GROUND_TRUTH."));
  {
    Param laps = integer("sim.laps", 1, 10000, MOCART_AT(sim.laps),
                         "times round a closed path (rectangle_cw/ccw, square_*, a closed file path; the rectangle "
                         "takes 93 s a lap, 39 are an hour); with any other scenario more than 1 is an error naming "
                         "`sim.laps`.",
                         "laps");
    laps.rule = "1 unless the path is closed";
    t.push_back(laps);
  }
  t.push_back(positive("sim.corner_radius_m", 100, "m", MOCART_AT(sim.corner_radius_m),
                       "rounded corners of rectangles and file paths."));
  t.push_back(
      positive("sim.rect_long_m", 10000, "m", MOCART_AT(sim.rect_long_m), "long side of the corridor rectangle."));
  t.push_back(positive("sim.rect_short_m", 10000, "m", MOCART_AT(sim.rect_short_m), "its short side."));
  cartKeys(t, "sim.cart", MOCART_AT(sim.nominal));
  t.push_back(positive("sim.motion.cruise_speed_mps", 10, "m/s", MOCART_AT(sim.motion.cruise_speed_mps),
                       "speed on straights."));
  t.push_back(
      positive("sim.motion.turn_speed_mps", 10, "m/s", MOCART_AT(sim.motion.turn_speed_mps), "speed through corners."));
  t.push_back(
      positive("sim.motion.accel_mps2", 100, "m/s^2", MOCART_AT(sim.motion.accel_mps2), "largest speed change."));
  t.push_back(nonneg("sim.motion.still_start_s", 3600, "s", MOCART_AT(sim.motion.still_start_s),
                     "standing still before moving."));
  t.push_back(
      nonneg("sim.motion.still_end_s", 3600, "s", MOCART_AT(sim.motion.still_end_s), "standing still after stopping."));
  t.push_back(number("sim.motion.speed_ripple", 0.0, 0.5, "fraction", MOCART_AT(sim.motion.speed_ripple),
                     "fraction of the speed modulated at the step frequency."));
  t.push_back(nonneg("sim.motion.pause_between_legs_s", 3600, "s", MOCART_AT(sim.motion.pause_between_legs_s),
                     "standing still between legs (shuttle)."));
  t.push_back(nonneg("sim.gait.lead_m", 10, "m", MOCART_AT(sim.gait.lead_m),
                     "how far the subject's pelvis walks ahead of the cart."));
  t.push_back(
      positive("sim.gait.step_length_m", 5, "m", MOCART_AT(sim.gait.step_length_m), "between foot placements."));
  t.push_back(nonneg("sim.gait.step_width_m", 2, "m", MOCART_AT(sim.gait.step_width_m), "between the feet."));
  t.push_back(
      nonneg("sim.gait.swing_clearance_m", 1, "m", MOCART_AT(sim.gait.swing_clearance_m), "peak swing-foot lift."));
  t.push_back(nonneg("sim.gait.slip_mean_m", 1, "m", MOCART_AT(sim.gait.slip_mean_m),
                     "how far the landing foot still slides (heel-strike slip, roll-over)."));
  t.push_back(nonneg("sim.gait.slip_sd_m", 1, "m", MOCART_AT(sim.gait.slip_sd_m), "step-to-step s.d. of that slip."));
  t.push_back(positive("sim.gait.slip_travel_m", 5, "m", MOCART_AT(sim.gait.slip_travel_m),
                       "pelvis travel over which it happens."));
  t.push_back(nonneg("sim.gait.strike_vibration_m", 0.1, "m", MOCART_AT(sim.gait.strike_vibration_m),
                     "amplitude of the heel-strike vibration."));
  t.push_back(
      positive("sim.gait.strike_vibration_hz", 1000, "Hz", MOCART_AT(sim.gait.strike_vibration_hz), "its frequency."));
  t.push_back(positive("sim.gait.strike_vibration_decay_s", 10, "s", MOCART_AT(sim.gait.strike_vibration_decay_s),
                       "its decay time constant."));
  t.push_back(positive("sim.gait.pelvis_height_m", 3, "m", MOCART_AT(sim.gait.pelvis_height_m), "pelvis height."));
  t.push_back(positive("sim.gait.swing_steps", 1.9, "step lengths of pelvis travel", MOCART_AT(sim.gait.swing_steps),
                       "pelvis travel per swing; stance is 2 - this; more than 1 runs (a flight phase)."));
}

void simEncodersGyroKeys(std::vector<Param>& t) {
  t.push_back(number("sim.encoders.rate_hz", 1.0, 1000.0, "Hz", MOCART_AT(sim.encoders.rate_hz),
                     "latch rate: the encoders' instants are `phase_s + k / rate_hz` after the session start."));
  t.push_back(checked(
      number("sim.encoders.phase_s", 0.0, 1.0, "s", MOCART_AT(sim.encoders.phase_s),
             "the first latch after the start; an error naming the key and the period if not within one period."),
      [](const SessionConfig& c) { return phaseWhy(c.sim.encoders.rate_hz, c.sim.encoders.phase_s); },
      "less than 1/`rate_hz`"));
  t.push_back(number("sim.encoders.left_diameter_error", -0.5, 0.5, "fraction",
                     MOCART_AT(sim.encoders.left_diameter_error), "true/nominal - 1 of the left wheel."));
  t.push_back(number("sim.encoders.right_diameter_error", -0.5, 0.5, "fraction",
                     MOCART_AT(sim.encoders.right_diameter_error), "true/nominal - 1 of the right wheel."));
  t.push_back(number("sim.encoders.separation_error", -0.5, 0.5, "fraction", MOCART_AT(sim.encoders.separation_error),
                     "true/nominal - 1 of the wheel separation."));
  t.push_back(nonneg("sim.encoders.turn_slip_sd", 1, "fraction", MOCART_AT(sim.encoders.turn_slip_sd),
                     "s.d. of the fractional heading error from scrubbing in turns."));
  t.push_back(positive("sim.encoders.turn_slip_corr_rad", 100, "rad", MOCART_AT(sim.encoders.turn_slip_corr_rad),
                       "turn over which that error decorrelates."));
  t.push_back(nonneg("sim.encoders.roll_noise_m_per_sqrt_m", 1, "m/sqrt(m)",
                     MOCART_AT(sim.encoders.roll_noise_m_per_sqrt_m), "random rolling error of each wheel."));
  t.push_back(number("sim.gyro.rate_hz", 1.0, 1000.0, "Hz", MOCART_AT(sim.gyro.rate_hz),
                     "output rate: the instants are `phase_s + k / rate_hz` after the session start."));
  t.push_back(checked(
      number("sim.gyro.phase_s", 0.0, 1.0, "s", MOCART_AT(sim.gyro.phase_s),
             "offset of the output instants; within one period."),
      [](const SessionConfig& c) { return phaseWhy(c.sim.gyro.rate_hz, c.sim.gyro.phase_s); },
      "less than 1/`rate_hz`"));
  t.push_back(number("sim.gyro.bias_radps", -1.0, 1.0, "rad/s", MOCART_AT(sim.gyro.bias_radps),
                     "turn-on bias (the default is about 100 deg/h)."));
  t.push_back(nonneg("sim.gyro.bias_sd_radps", 1, "rad/s", MOCART_AT(sim.gyro.bias_sd_radps),
                     "session-to-session s.d. of the bias."));
  t.push_back(nonneg("sim.gyro.bias_walk_radps_per_sqrt_s", 1, "rad/s/sqrt(s)",
                     MOCART_AT(sim.gyro.bias_walk_radps_per_sqrt_s), "bias random walk."));
  t.push_back(nonneg("sim.gyro.angle_random_walk_rad_per_sqrt_s", 1, "rad/sqrt(s)",
                     MOCART_AT(sim.gyro.angle_random_walk_rad_per_sqrt_s), "angle random walk (white rate noise)."));
  t.push_back(
      number("sim.gyro.scale_error", -0.5, 0.5, "fraction", MOCART_AT(sim.gyro.scale_error), "output/true rate - 1."));
  t.push_back(number("sim.gyro.temperature_start_c", -60, 120, "deg C", MOCART_AT(sim.gyro.temperature_start_c),
                     "temperature at the start."));
  t.push_back(
      number("sim.gyro.temperature_rise_c", -50, 50, "deg C", MOCART_AT(sim.gyro.temperature_rise_c), "warm-up."));
  t.push_back(positive("sim.gyro.temperature_tau_s", 1e6, "s", MOCART_AT(sim.gyro.temperature_tau_s),
                       "warm-up time constant."));
  t.push_back(number("sim.gyro.bias_temp_coeff_radps_per_c", -0.01, 0.01, "rad/s/C",
                     MOCART_AT(sim.gyro.bias_temp_coeff_radps_per_c), "bias per deg C."));
}

void simMocapSceneKeys(std::vector<Param>& t) {
  t.push_back(number("sim.mocap.rate_hz", 1.0, 2000.0, "Hz", MOCART_AT(sim.mocap.rate_hz),
                     "frame rate: the frames are at `phase_s + k / rate_hz` after the session start."));
  t.push_back(checked(
      number("sim.mocap.phase_s", 0.0, 1.0, "s", MOCART_AT(sim.mocap.phase_s),
             "the first frame after the start; within one period."),
      [](const SessionConfig& c) { return phaseWhy(c.sim.mocap.rate_hz, c.sim.mocap.phase_s); },
      "less than 1/`rate_hz`"));
  t.push_back(integer("sim.mocap.extra_markers", 0, 500, MOCART_AT(sim.mocap.extra_markers),
                      "more markers on the subject's body, `BODY_01`... (not in GROUND_TRUTH; their own random "
                      "stream).",
                      "markers"));
  t.push_back(nonneg("sim.mocap.still_noise_m", 1, "m", MOCART_AT(sim.mocap.still_noise_m),
                     "per-marker noise with the cart still (paper: 0.024 mm)."));
  t.push_back(nonneg("sim.mocap.vibration_sd_m", 1, "m", MOCART_AT(sim.mocap.vibration_sd_m),
                     "s.d. of the cart's vibration while moving (paper: 2.27 mm)."));
  t.push_back(positive("sim.mocap.vibration_ref_speed_mps", 10, "m/s", MOCART_AT(sim.mocap.vibration_ref_speed_mps),
                       "the speed at which the vibration reaches its s.d."));
  t.push_back(positive("sim.mocap.vibration_corr_s", 10, "s", MOCART_AT(sim.mocap.vibration_corr_s),
                       "correlation time of the vibration."));
  t.push_back(nonneg("sim.mocap.marker_dropout_per_s", 1000, "1/s", MOCART_AT(sim.mocap.marker_dropout_per_s),
                     "rate of single-marker dropouts."));
  t.push_back(positive("sim.mocap.marker_dropout_mean_s", 3600, "s", MOCART_AT(sim.mocap.marker_dropout_mean_s),
                       "mean dropout length."));
  t.push_back(nonneg("sim.mocap.foot_occlusion_per_s", 1000, "1/s", MOCART_AT(sim.mocap.foot_occlusion_per_s),
                     "rate of whole-foot occlusions."));
  t.push_back(positive("sim.mocap.foot_occlusion_mean_s", 3600, "s", MOCART_AT(sim.mocap.foot_occlusion_mean_s),
                       "mean occlusion length."));
  t.push_back(
      nonneg("sim.mocap.residual_m", 1, "m", MOCART_AT(sim.mocap.residual_m), "typical reconstruction residual."));
  t.push_back(of(Kind::kSurvey, "sim.scene.markers_file", MOCART_AT(sim.scene.markers),
                 "(\"\" = none) a CSV `label,x_m,y_m,z_m` of their true positions in the world frame (the cart at "
                 "the start), m, relative to the session file; a missing or bad file is an error naming "
                 "`sim.scene.markers_file`, the path and the line."));
  viewKeys(t, "sim.scene", MOCART_AT(sim.scene.view), [](const SessionConfig& c) -> std::string {
    const MocapView& v = c.sim.scene.view;
    return v.max_x_m > v.min_x_m ? "" : "expected more than view_min_x_m";
  });
}

void driversGyroEncodersKeys(std::vector<Param>& t) {
  // ---- drivers
  t.push_back(choice("drivers.gyro.protocol", {"kvh_format_a", "dsp3000"}, MOCART_AT(drivers.gyro.protocol),
                     "`kvh_format_a` (DSP-1760/1750/1725 binary) or `dsp3000` (ASCII)."));
  t.push_back(
      of(Kind::kText, "drivers.gyro.device", MOCART_AT(drivers.gyro.device), "serial device (use a udev symlink)."));
  t.push_back(integer("drivers.gyro.baud", 0, 4000000, MOCART_AT(drivers.gyro.baud),
                      "Bd; 0 = the protocol's default (921600 Format A, 38400 DSP-3000).", "Bd"));
  t.push_back(nonneg("drivers.gyro.rate_hz", 100000, "Hz", MOCART_AT(drivers.gyro.rate_hz),
                     "the device's output rate; 0 = the protocol's default (1000 Format A, 100 DSP-3000)."));
  t.push_back(choice("drivers.gyro.output", {"rate", "delta_angle"}, MOCART_AT(drivers.gyro.output),
                     "Format A: what the device sends."));
  t.push_back(choice("drivers.gyro.units", {"rad", "deg"}, MOCART_AT(drivers.gyro.units), "Format A: its units."));
  t.push_back(choice("drivers.gyro.axis", {"x", "y", "z"}, MOCART_AT(drivers.gyro.axis),
                     "the device axis that is the cart's yaw axis."));
  t.push_back(checked(
      number("drivers.gyro.sign", -1, 1, "+1 or -1", MOCART_AT(drivers.gyro.sign),
             "+1, or -1 if that axis points down."),
      [](const SessionConfig& c) { return signWhy(c.drivers.gyro.sign); }, "+1 or -1"));
  t.push_back(choice("drivers.gyro.dsp3000_mode", {"rate", "incremental", "integrated"},
                     MOCART_AT(drivers.gyro.dsp3000_mode), "the DSP-3000's mode, set at start."));
  t.push_back(of(Kind::kFlag, "drivers.gyro.zero_on_start", MOCART_AT(drivers.gyro.zero_on_start),
                 "DSP-3000: send Z (zero the integrated angle) at start."));
  {
    // "(fraction)": the unit as this key's messages have always said it.
    Param drift = number("drivers.gyro.max_clock_drift", 0, 0.01, "(fraction)", MOCART_AT(drivers.gyro.max_clock_drift),
                         "rate error of the device's output clock (counter x period) the clock mapping allows.");
    drift.doc_unit = "fraction";
    t.push_back(drift);
  }
  t.push_back(of(Kind::kFlag, "drivers.gyro.raw_capture", MOCART_AT(drivers.gyro.raw_capture),
                 "publish the received bytes on RAW_GYRO."));
  t.push_back(choice("drivers.encoders.source", {"serial", "linux_counter"}, MOCART_AT(drivers.encoders.source),
                     "`serial` (the mocart encoder protocol) or `linux_counter`."));
  t.push_back(of(Kind::kText, "drivers.encoders.device", MOCART_AT(drivers.encoders.device), "serial device."));
  t.push_back(integer("drivers.encoders.baud", 1, 4000000, MOCART_AT(drivers.encoders.baud), "Bd.", "Bd"));
  t.push_back(of(Kind::kText, "drivers.encoders.counter_dir", MOCART_AT(drivers.encoders.counter_dir),
                 "linux_counter: the counter device in sysfs."));
  t.push_back(of(Kind::kText, "drivers.encoders.left_count", MOCART_AT(drivers.encoders.left_count),
                 "linux_counter: the count of the left wheel."));
  t.push_back(of(Kind::kText, "drivers.encoders.right_count", MOCART_AT(drivers.encoders.right_count),
                 "linux_counter: the count of the right wheel."));
  t.push_back(of(Kind::kText, "drivers.encoders.chardev", MOCART_AT(drivers.encoders.chardev),
                 "linux_counter: /dev/counterN for events; \"\" = poll sysfs."));
  t.push_back(positive("drivers.encoders.poll_hz", 10000, "Hz", MOCART_AT(drivers.encoders.poll_hz),
                       "linux_counter: the sysfs poll rate."));
  t.push_back(checked(
      integer("drivers.encoders.left_sign", -1, 1, MOCART_AT(drivers.encoders.left_sign),
              "+1 or -1 so that forward counts up."),
      [](const SessionConfig& c) { return signWhy(c.drivers.encoders.left_sign); }, "+1 or -1"));
  t.push_back(checked(
      integer("drivers.encoders.right_sign", -1, 1, MOCART_AT(drivers.encoders.right_sign),
              "the same for the right wheel."),
      [](const SessionConfig& c) { return signWhy(c.drivers.encoders.right_sign); }, "+1 or -1"));
  t.push_back(number("drivers.encoders.max_clock_drift", 0, 0.01, "fraction",
                     MOCART_AT(drivers.encoders.max_clock_drift),
                     "device clock drift the clock mapping allows (1e-4 = 100 ppm)."));
  t.push_back(of(Kind::kFlag, "drivers.encoders.raw_capture", MOCART_AT(drivers.encoders.raw_capture),
                 "publish the received bytes on RAW_ENCODERS."));
}

void driversMocapKeys(std::vector<Param>& t) {
  t.push_back(choice("drivers.mocap.source", {"qtm", "c3d", "trc"}, MOCART_AT(drivers.mocap.source),
                     "a QTM server, or a C3D or TRC file replayed as a live stream."));
  t.push_back(of(Kind::kText, "drivers.mocap.host", MOCART_AT(drivers.mocap.host), "qtm: the QTM computer."));
  t.push_back(
      integer("drivers.mocap.port", 1, 65535, MOCART_AT(drivers.mocap.port), "qtm: the little-endian RT port."));
  t.push_back(choice("drivers.mocap.component", {"3d", "3dres", "3dnolabels"}, MOCART_AT(drivers.mocap.component),
                     "qtm: the component streamed."));
  t.push_back(of(Kind::kText, "drivers.mocap.file", MOCART_AT(drivers.mocap.file),
                 "c3d/trc: the file replayed as a live stream."));
  t.push_back(nonneg("drivers.mocap.file_speed", 1000, "factor", MOCART_AT(drivers.mocap.file_speed),
                     "c3d/trc: replay speed factor (0 = as fast as possible)."));
  t.push_back(choice("drivers.mocap.file_units", {"auto", "mm", "m"}, MOCART_AT(drivers.mocap.file_units),
                     "c3d/trc: `auto` (from the file), `mm` or `m`."));
  t.push_back(numList("drivers.mocap.rotation_rpy_deg", -360, 360, "deg", "roll, pitch, yaw",
                      MOCART_AT(drivers.mocap.rotation_rpy_deg),
                      "mocap frame -> cart frame rotation (roll, pitch, yaw); OpenSim's Y-up: [90, 0, 0]."));
  t.push_back(numList("drivers.mocap.translation_m", -1000, 1000, "m", "x, y, z",
                      MOCART_AT(drivers.mocap.translation_m), "position of the mocap origin in the cart frame."));
  t.push_back(number("drivers.mocap.max_clock_drift", 0, 0.01, "fraction", MOCART_AT(drivers.mocap.max_clock_drift),
                     "QTM clock drift allowed by the clock mapping."));
  t.push_back(of(Kind::kFlag, "drivers.mocap.raw_capture", MOCART_AT(drivers.mocap.raw_capture),
                 "qtm: publish the received bytes on RAW_MOCAP."));
}

void lcmKeys(std::vector<Param>& t) {
  // ---- lcm
  t.push_back(of(Kind::kText, "lcm.url", MOCART_AT(lcm_url),
                 "the LCM URL (\"\" = `$LCM_DEFAULT_URL` or LCM's default `udpm://239.255.76.67:7667?ttl=0`). On a "
                 "cart LAN use `ttl=1`. `--lcm-url` on the command line overrides it."));
}

std::vector<Param> makeParams() {
  std::vector<Param> t;
  cartSectionKeys(t);
  gyroKeys(t);
  estimatorTopKeys(t);
  estimatorFootKeys(t);
  estimatorFusedGateLimitsVibrationKeys(t);
  estimatorClosedPathKeys(t);
  fiducialsKeys(t);
  simPathMotionGaitKeys(t);
  simEncodersGyroKeys(t);
  simMocapSceneKeys(t);
  driversGyroEncodersKeys(t);
  driversMocapKeys(t);
  lcmKeys(t);
  return t;
}

#undef MOCART_AT

// Keys that moved, old -> new. The fused filter's priors of what calibration leaves unknown became the cart's and
// the gyro's: the gyro method's closed-path model uses them too.
std::vector<MovedKey> makeMovedKeys() {
  return {
      {"estimator.fused.roll_noise_m_per_sqrt_m", "cart.roll_noise_m_per_sqrt_m"},
      {"estimator.fused.wheel_scale_sd", "cart.distance_scale_sd"},
      {"estimator.fused.diameter_ratio_sd", "cart.diameter_ratio_sd"},
      {"estimator.fused.separation_sd", "cart.separation_sd"},
      {"estimator.fused.gyro_scale_sd", "gyro.scale_sd"},
  };
}

std::vector<SectionDoc> makeSections() {
  return {
      {"cart", "what the estimator believes about the cart",
       "Eq. 3 uses each wheel's own diameter. Only the estimator reads these: the simulated cart is `sim.cart`, so a "
       "calibrated `cart` section can be checked against a simulation whose truth it does not move. "
       "`mocart-calibrate` writes this section (and `gyro`) from recorded sessions: UMBmark-style loops, straight "
       "runs, turns, a standstill or a reference trajectory (docs/tools.md). With the geometry it writes what is "
       "still unknown about it (`roll_noise_m_per_sqrt_m` and the `*_sd` keys): every method that models its "
       "odometry's errors reads these (the fused filter, the gyro track's closed-path correction), so they are the "
       "cart's, not one filter's. Their defaults are conservative, for a cart nobody has calibrated (the simulated "
       "cart's truth is 0.0008 m/sqrt(m) rolling)."},
      {"gyro", "what the estimator believes about the yaw gyro",
       "`mocart-calibrate` measures these; the defaults are the simulated gyro's data sheet, not a calibration (the "
       "simulated gyro itself is `sim.gyro`). `scale_sd` is what is still unknown about `scale_factor`, as the "
       "`cart` section's `*_sd` keys are for the geometry."},
      {"estimator", "", ""},
      {"estimator.foot", "the foot-referenced method", ""},
      {"estimator.foot.kalman", "the foot method's speed filter", ""},
      {"estimator.fused", "the fused filter's own noise figures",
       "docs/fused.md; the gyro's come from `gyro:`, the rolling noise and the priors of what calibration leaves "
       "unknown from `cart:` and `gyro:`. The defaults are deliberately conservative, for a cart nobody has "
       "calibrated: wider than a measured cart's (the simulated cart's truth is 0.015 scrubbing), so that the "
       "covariance still contains the error of an uncalibrated cart; `mocart-calibrate` fits every one of them from "
       "recorded sessions and writes them here (docs/tools.md, mocart-calibrate)."},
      {"estimator.gate", "which stamps and sequence numbers may enter the time order", "docs/processes.md."},
      {"estimator.limits", "physically plausible values", "Beyond them a sample is a bad value."},
      {"estimator.vibration", "the cameras' common-mode shake",
       "Estimated from the stationary markers in view and removed from each frame before the methods, from "
       "`MARKERS_WORLD` and (two-sided) from `MARKERS_WORLD_SMOOTHED` (docs/vibration_removal.md)."},
      {"estimator.closed_path", "a closed path's end error spread over it",
       "Offline (`gyro_closed`, `fused_closed`; docs/closed_path.md)."},
      {"fiducials", "markers fixed at surveyed ground positions",
       "Absolute fixes for the fused filter (docs/fiducials.md). The `view_*` keys are where the cameras can see a "
       "marker, a box in the cart frame."},
      {"sim", "the simulation",
       "Used by the drivers with `--sim` and by mocart-simlog. Paths (`rect_long_m`, `rect_short_m`, "
       "`corner_radius_m`), motion, gait and the sensor error models. Each key is explained, with the physics behind "
       "it and its effect on the paper's figures, in docs/simulation.md.\n\n"
       "Rates and phases (docs/simulation.md, \"Rates, phases and long sessions\"): a sensor's instants are "
       "`phase_s + k / rate_hz` after the session start; `phase_s` must be in [0, 1/`rate_hz`) (one period), an "
       "error naming the key and the period otherwise. config/real_rates.yaml is a real cart's rates; "
       "config/real_rates_1h.yaml the same for an hour."},
      {"sim.cart", "the simulated cart as built",
       "The keys of `cart`, with the same defaults, independent of `cart` (what the estimator believes). The true "
       "cart is this geometry times (1 + `sim.encoders.*_error`): the truth is `sim`'s alone, whatever `cart` says "
       "(docs/simulation.md, \"What is true and what is believed\")."},
      {"sim.motion", "", ""},
      {"sim.gait", "", ""},
      {"sim.encoders", "", ""},
      {"sim.gyro", "", ""},
      {"sim.mocap", "", ""},
      {"sim.scene", "markers fixed in the world, seen by the simulated mocap",
       "docs/scene.md; `mocart-scene` writes the files. The `view_*` keys are the box in the cart frame the cameras "
       "see. `fiducials.survey_file` is what the estimator believes (see `fiducials`); the scene is the truth."},
      {"drivers", "the real device backends", "Used when a driver runs without `--sim` (docs/devices.md)."},
      {"drivers.gyro", "", ""},
      {"drivers.encoders", "", ""},
      {"drivers.mocap", "", ""},
      {"lcm", "", ""},
  };
}

/// The YAML node of a key's value (valueOf), from a config it may read through the table's accessors.
YAML::Node nodeOf(const Param& p, SessionConfig& c) {
  auto flowList = [](const auto& v) {
    YAML::Node n(YAML::NodeType::Sequence);
    for (const auto& e : v) n.push_back(e);
    n.SetStyle(YAML::EmitterStyle::Flow);
    return n;
  };
  return std::visit(
      [&](auto& f) -> YAML::Node {
        auto& v = f(c);
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, double>) {
          return YAML::Node(numberText(v));
        } else if constexpr (std::is_same_v<T, int> || std::is_same_v<T, int64_t>) {
          return YAML::Node(std::to_string(v));
        } else if constexpr (std::is_same_v<T, bool>) {
          return YAML::Node(v ? "true" : "false");
        } else if constexpr (std::is_same_v<T, std::string>) {
          return YAML::Node(v);
        } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
          return flowList(v);
        } else if constexpr (std::is_same_v<T, std::array<double, 3>>) {
          std::vector<std::string> s;
          for (double x : v) s.push_back(numberText(x));
          return flowList(s);
        } else if constexpr (std::is_same_v<T, Method>) {
          return YAML::Node(std::string(methodName(v)));
        } else if constexpr (std::is_same_v<T, std::array<bool, kNumStreams>>) {
          std::vector<std::string> s;
          for (const InputInfo& i : kInputs) {
            if (v[static_cast<int>(i.stream)]) s.push_back(i.name);
          }
          return flowList(s);
        } else {
          static_assert(std::is_same_v<T, std::vector<FixedMarker>>);
          if (!v.empty()) {
            throw std::invalid_argument("config key '" + p.key +
                                        "': a survey file's name is not kept, only its markers");
          }
          return YAML::Node("");
        }
      },
      p.at);
}

}  // namespace

const std::vector<Param>& params() {
  static const std::vector<Param> t = makeParams();
  return t;
}

const std::vector<SectionDoc>& sections() {
  static const std::vector<SectionDoc> s = makeSections();
  return s;
}

const std::vector<MovedKey>& movedKeys() {
  static const std::vector<MovedKey> m = makeMovedKeys();
  return m;
}

const Param* find(const std::string& key) {
  static const std::map<std::string, const Param*> by_key = [] {
    std::map<std::string, const Param*> m;
    for (const Param& p : params()) m[p.key] = &p;
    return m;
  }();
  auto it = by_key.find(key);
  return it == by_key.end() ? nullptr : it->second;
}

std::string numberText(double x) {
  char buf[40];
  if (x == std::floor(x) && std::abs(x) < 1e15) {  // a whole number: all its digits, no exponent (30, not 3e+01)
    std::snprintf(buf, sizeof buf, "%.0f", x);
    return buf;
  }
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  return buf;
}

YAML::Node valueOf(const SessionConfig& cfg, const std::string& key) {
  const Param* p = find(key);
  if (!p) throw std::invalid_argument("'" + key + "' is not a key of the session file (files/src/config_table.cpp)");
  SessionConfig c = cfg;
  return nodeOf(*p, c);
}

void setKey(YAML::Node& root, const std::string& key, const SessionConfig& cfg) {
  setNode(root, key, valueOf(cfg, key));
}

void setNode(YAML::Node& root, const std::string& key, const YAML::Node& value) {
  if (!find(key))
    throw std::invalid_argument("'" + key + "' is not a key of the session file (files/src/config_table.cpp)");
  // Descend by handles: operator[] on a non-const node makes the missing mappings.
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (!next.IsMap()) next = YAML::Node(YAML::NodeType::Map);
    chain.push_back(next);
  }
  chain.back()[parts.back()] = value;
  for (size_t i = chain.size() - 1; i > 0; --i) chain[i - 1][parts[i - 1]] = chain[i];
  root = chain.front();
}

void setSection(YAML::Node& root, const std::string& section, const SessionConfig& cfg) {
  for (const Param& p : params()) {
    if (p.key.rfind(section + ".", 0) == 0) setKey(root, p.key, cfg);
  }
}

void eraseKey(YAML::Node& root, const std::string& key) {
  // Down by copies of handles (a node's operator= would rebind what it refers to), reading through const nodes
  // (the non-const operator[] makes the mappings it descends into).
  YAML::Node at = root;
  for (size_t start = 0;;) {
    if (!at.IsMap()) return;
    const size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (dot == std::string::npos) {
      at.remove(part);
      return;
    }
    const YAML::Node& cat = at;
    YAML::Node next(cat[part]);
    if (!next) return;
    at.reset(next);
    start = dot + 1;
  }
}

std::string emit(const YAML::Node& root, const std::vector<std::string>& comments) {
  std::string out;
  for (const std::string& c : comments) out += c.empty() ? "#\n" : "# " + c + "\n";
  if (root.IsMap() && root.size() > 0) {
    YAML::Emitter e;
    e.SetIndent(2);
    e << root;
    out += e.c_str();
    out += "\n";
  }
  return out;
}

std::string rangeText(const Param& p) {
  return (p.lo_open ? "(" : "[") + numberText(p.lo) + ", " + numberText(p.hi) + "]";
}

}  // namespace mocart::config
