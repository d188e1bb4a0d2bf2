#include "mocart/tools/calibrate.hpp"

#include "mocart/config.hpp"
#include "mocart/config_table.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/io/session_log.hpp"
#include "mocart/process.hpp"
#include "mocart/reporting/calibration_plot.hpp"
#include "mocart/reporting/format.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace mocart::tools::calibrate {

namespace {

std::string fmt(const char* f, double v) { return reporting::formatted(f, v); }

[[noreturn]] void bad(const Session& s, const std::string& why) { throw InputError(s.path + ": " + why); }

}  // namespace

Session readSession(const std::string& path, bool with_mocap) {
  session_log::ReadOptions ro;
  ro.markers = false;
  ro.mocap = with_mocap;
  ro.truth_markers = false;
  ro.inputs = true;
  session_log::SessionLog log = session_log::read(path, ro);
  Session s;
  s.path = path;
  s.encoders = std::move(log.encoders);
  s.gyro = std::move(log.gyro);
  double yaw_prev = 0, yaw_acc = 0;
  for (const sim::TruthSample& t : log.truth) {
    yaw_acc = s.truth.empty() ? t.yaw_rad : yaw_acc + wrapAngle(t.yaw_rad - yaw_prev);
    yaw_prev = t.yaw_rad;
    s.truth.push_back({t.time_us, t.x_m, t.y_m, yaw_acc, t.distance_m});
  }
  if (log.info) session_log::copyPath(*log.info, s);
  s.mocap = std::move(log.mocap);
  s.skipped = session_log::skippedReport(log);
  if (s.encoders.size() < 2) throw InputError(path + ": no ENCODERS samples: not a mocart session with wheel data");
  auto by_time = [](const auto& a, const auto& b) { return a.time_us < b.time_us; };
  std::stable_sort(s.encoders.begin(), s.encoders.end(), by_time);
  std::stable_sort(s.gyro.begin(), s.gyro.end(), by_time);
  return s;
}

LoopFit fitLoops(const std::vector<Session>& loops, const WheelGeometry& g, bool assume_closed) {
  if (loops.empty()) throw InputError("loops: no sessions given");
  for (const Session& s : loops) {
    const Replay r = replayWheels(s, g);
    if (std::abs(r.distance_m) < 1.0) bad(s, "the cart does not move (< 1 m): not a loop");
    if (!isClosed(s, assume_closed))
      bad(s, "not a closed path (SESSION_INFO and GROUND_TRUTH say the end is not the start; --closed forces it)");
    if (std::abs(r.yaw_rad) < deg2rad(270.0))
      bad(s, "turns only " + fmt("%.0f", rad2deg(r.yaw_rad)) +
                 " deg: a loop must turn 360 deg (a straight or "
                 "shuttle run cannot calibrate the wheel ratio)");
  }
  return closeLoops(loops, g, assume_closed);
}

double fitDistanceScale(const std::vector<Session>& straights, const WheelGeometry& g, double length_m,
                        std::vector<double>* per_run) {
  if (straights.empty()) throw InputError("straight: no sessions given");
  std::vector<double> k;
  for (const Session& s : straights) {
    const Replay r = replayWheels(s, g);
    if (std::abs(r.distance_m) < 1.0) bad(s, "the cart does not move (< 1 m): no distance to calibrate");
    if (std::abs(r.yaw_rad) > deg2rad(20.0) || r.turned_rad > deg2rad(45.0))
      bad(s, "turns " + fmt("%.0f", rad2deg(r.yaw_rad)) + " deg: not a straight run");
    const double truth = straightLength(s, length_m);
    if (!std::isfinite(truth)) bad(s, "no GROUND_TRUTH and no --length: the run's true length is unknown");
    k.push_back(truth / std::abs(r.distance_m));
  }
  if (per_run) *per_run = k;
  return meanOf(k);
}

TurnFit fitGyroScale(const std::vector<Session>& runs, bool assume_closed) {
  if (runs.empty()) throw InputError("turns: no sessions given");
  TurnFit f;
  for (const Session& s : runs) {
    const GyroTurn t = gyroTurn(s, assume_closed);
    if (!t.bias_known) bad(s, "no standstill of 1 s at the start or end: the gyro bias is unknown");
    if (!t.reference_known) bad(s, "neither GROUND_TRUTH nor a closed path: the angle turned is unknown");
    if (std::abs(t.reference_rad) < kPi)
      bad(s, "turns " + fmt("%.0f", rad2deg(t.reference_rad)) + " deg: too little to fit a gyro scale");
    f.per_run.push_back(t.reference_rad / t.angle_rad);
    f.turns.push_back(t.turns);
  }
  f.scale_factor = meanOf(f.per_run);
  return f;
}

AllanFit allanFromStandstill(const Session& s) {
  const Standstill still = longestStandstill(s);
  if (still.duration_s < 100.0)
    bad(s, "the longest standstill with gyro data lasts " + fmt("%.1f", still.duration_s) +
               " s: the Allan deviation needs at least 100 s still (e.g. scenario still_600s)");
  return allanOf(still);
}

std::string allanCsv(const AllanFit& f) {
  std::ostringstream o;
  o << "tau_s,adev_radps,m,arw_line_radps,rrw_line_radps\n";
  for (const AllanPoint& p : f.points) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.6g,%.9g,%lld,%.9g,%.9g\n", p.tau_s, p.adev, static_cast<long long>(p.m),
                  f.arw_rad_per_sqrt_s / std::sqrt(p.tau_s), f.rrw_radps_per_sqrt_s * std::sqrt(p.tau_s / 3.0));
    o << buf;
  }
  return o.str();
}

ReferenceFit fitReference(const std::vector<Session>& runs_in, const WheelGeometry& g, double window_s) {
  if (runs_in.empty()) throw InputError("reference: no sessions given");
  // The reference's clock against the robot's: the lag that best lines up its heading increments with the gyro's.
  std::vector<Session> runs = runs_in;
  const double lag_s = alignReferences(runs);
  std::vector<RunWindows> per_run;
  for (const Session& s : runs) {
    if (s.truth.size() < 10) bad(s, "no GROUND_TRUTH: nothing to calibrate against");
    per_run.push_back(referenceWindows(s, window_s));
    if (per_run.back().distance_m < 1.0) bad(s, "the reference shows less than 1 m of motion: nothing to calibrate");
    if (per_run.back().turned_rad < deg2rad(90))
      bad(s, "the reference turns less than 90 deg: the wheelbase cannot be fitted");
  }
  ReferenceFit f = fitReferenceWindows(runs, per_run, g);
  f.lag_s = lag_s;
  return f;
}

namespace {

/// The rolling noise from the straights (NoiseFit), or the base's kept.
void noiseFromStraights(NoiseFit& nf, const std::vector<Session>& straights, const Result& res, const Request& req) {
  OdometryUncertainty& f = nf.uncertainty;
  const double roll = fitRollNoise(straights, res.geometry, req.straight_length_m, nf.roll_runs);
  if (std::isfinite(roll)) {
    nf.roll = true;
    f.roll_noise_m_per_sqrt_m = roll;
    nf.lines.push_back("noise: rolling " + fmt("%.3g", roll) + " m/sqrt(m) per wheel from " +
                       std::to_string(nf.roll_runs) + " straight runs' distance residuals");
  } else if (!straights.empty()) {
    nf.lines.push_back("noise: rolling not fitted (needs 3 straight runs of known length; " +
                       std::to_string(nf.roll_runs) + " given): kept " + fmt("%.3g", f.roll_noise_m_per_sqrt_m));
  }
}

/// The scrubbing fraction from the loops (NoiseFit), with the rolling noise found, or the base's kept.
void noiseFromLoops(NoiseFit& nf, const std::vector<Session>& loops, const Result& res, const Request& req) {
  if (loops.empty()) return;
  FusedConfig& f = nf.fused;
  const double scrub = fitScrubFraction(loops, res.geometry, nf.uncertainty.roll_noise_m_per_sqrt_m, req.assume_closed);
  if (std::isfinite(scrub)) {
    nf.scrub = true;
    nf.scrub_loops = static_cast<int>(loops.size());
    f.scrub_fraction = std::max(scrub, 0.002);
    nf.lines.push_back("noise: scrubbing " + fmt("%.4f", f.scrub_fraction) + " of the angle turned from " +
                       std::to_string(loops.size()) + " loops' wheel-odometry heading residuals" +
                       (scrub < 0.002 ? " (the residuals are all rolling noise: floor 0.002)" : ""));
  } else {
    nf.lines.push_back("noise: scrubbing not fitted (needs 4 loops): kept " + fmt("%.4f", f.scrub_fraction));
  }
}

/// The foot speed's scale error per walk and the noise about it (NoiseFit), or the base's kept.
void noiseFromWalks(NoiseFit& nf, const std::vector<Session>& straights, const Result& res, const FootConfig& foot) {
  FusedConfig& f = nf.fused;
  const FootSpeedFit fs = fitFootSpeed(straights, res.geometry, foot);
  const std::vector<double>& foot_res = fs.residuals_mps;
  if (foot_res.size() >= 10) {
    nf.foot = true;
    nf.foot_windows = static_cast<int>(foot_res.size());
    double s2 = 0;
    for (double r : foot_res) s2 += r * r;
    f.foot_speed_noise_mps = std::sqrt(s2 / static_cast<double>(foot_res.size()));
    f.foot_speed_bias = meanOf(fs.bias_per_walk);
    // One walk's scatter of the bias (conservative), a floor of 0.2 %; with one walk, the default's s.d. stays.
    const double sd = sampleSd(fs.bias_per_walk);
    if (std::isfinite(sd)) f.foot_speed_bias_sd = std::max(sd, 0.002);
    nf.lines.push_back("noise: foot speed " + fmt("%.4f", f.foot_speed_noise_mps) + " m/s about its scale error " +
                       fmt("%+.4f", f.foot_speed_bias) + " (s.d. " + fmt("%.4f", f.foot_speed_bias_sd) +
                       ", heel slip) from " + std::to_string(foot_res.size()) + " 1 s windows of " +
                       std::to_string(fs.bias_per_walk.size()) + " walks against the calibrated encoders");
  } else if (!straights.empty()) {
    nf.lines.push_back("noise: foot speed not fitted (" + std::to_string(foot_res.size()) +
                       " 1 s windows with a planted foot in the straights; 10 needed): kept " +
                       fmt("%.3f", f.foot_speed_noise_mps));
  }
}

/// The prior s.d. of what was fitted: one run's scatter (conservative), or the fit's own 1 sigma; with a floor.
void noisePriors(NoiseFit& nf, const Result& res, const std::vector<double>& scale_per_run) {
  OdometryUncertainty& f = nf.uncertainty;
  auto prior = [&](const char* what, double& sd, double v, double floor) {
    if (!std::isfinite(v)) return;
    sd = std::max(v, floor);
    nf.lines.push_back(std::string("noise: ") + what + " prior s.d. " + fmt("%.4f", sd));
  };
  if (res.has_scale)
    prior("wheel scale (per-run spread of the straights)", f.distance_scale_sd, sampleSd(scale_per_run), 0.001);
  if (res.has_turns)
    prior("gyro scale (per-run spread of the turns)", f.gyro_scale_sd, sampleSd(res.turns.per_run), 0.0005);
  if (res.has_loops) {
    prior("diameter ratio (the loop fit's 1 sigma)", f.diameter_ratio_sd, res.loops.ratio_sd, 0.0005);
    prior("separation (the loop fit's 1 sigma)", f.separation_sd, res.loops.wheelbase_sd, 0.0005);
  }
  if (res.has_reference) {
    const ReferenceFit& r = res.reference;
    // The totals fit: the path length of a noisy reference is good to about 1 %, the net turn to about 0.5 %.
    const double ws = r.totals ? 0.01 : std::max(r.sd_left, r.sd_right);
    const double gs = r.totals ? 0.005 : r.sd_gyro_scale;
    if (!res.has_scale) prior("wheel scale (the reference fit's 1 sigma)", f.distance_scale_sd, ws, 0.001);
    if (!res.has_turns) prior("gyro scale (the reference fit's 1 sigma)", f.gyro_scale_sd, gs, 0.0005);
  }
}

/// The noise figures from the sessions the geometry was fitted on (NoiseFit).
NoiseFit fitNoise(const Result& res, const std::vector<Session>& straights, const std::vector<Session>& loops,
                  const std::vector<double>& scale_per_run, const Request& req, const FootConfig& foot) {
  NoiseFit nf;
  nf.uncertainty = res.nominal_uncertainty;
  nf.fused = res.nominal_fused;
  noiseFromStraights(nf, straights, res, req);
  noiseFromLoops(nf, loops, res, req);
  noiseFromWalks(nf, straights, res, foot);
  noisePriors(nf, res, scale_per_run);
  return nf;
}

std::string names(const std::vector<std::string>& v) {
  std::string o;
  for (const auto& p : v) o += (o.empty() ? "" : " ") + baseName(p);
  return o;
}

void writeAllan(const Request& req, const AllanFit& allan) {
  if (!req.allan_csv.empty()) {
    std::ofstream o(req.allan_csv);
    o << allanCsv(allan);
    if (!o.flush()) throw std::runtime_error("cannot write " + req.allan_csv);
  }
  if (!req.allan_png.empty()) allanPlot(allan, req.allan_png);
}

/// One calibration run: the sessions, each read once, and the progress over its steps (every distinct session
/// read, every fit, every session of the before/after table).
struct Calibration {
  const Request& req;
  Result& res;
  std::map<std::string, Session> cache;
  int steps_done = 0, steps_total = 0;

  Calibration(const Request& r, Result& out) : req(r), res(out) { steps_total = countSteps(r); }

  static int countSteps(const Request& req) {
    std::set<std::string> all, moving;
    int fits = 0;
    for (const auto* list : {&req.reference, &req.loops, &req.straights, &req.turns, &req.still}) {
      for (const auto& p : *list) {
        all.insert(p);
        if (list != &req.still) moving.insert(p);
      }
      fits += list->empty() ? 0 : 1;
    }
    return fits + static_cast<int>(all.size() + moving.size());
  }

  void step() {
    ++steps_done;
    if (req.on_progress) req.on_progress(steps_done, steps_total);
  }

  /// The sessions, read on first use (again with MOCAP when it was read before without its frames).
  std::vector<Session> load(const std::vector<std::string>& paths, bool with_mocap = false) {
    std::vector<Session> out;
    for (const auto& p : paths) {
      auto it = cache.find(p);
      if (it != cache.end() && with_mocap && it->second.mocap.empty()) {
        it->second = readSession(p, true);
      } else if (it == cache.end()) {
        it = cache.emplace(p, readSession(p, with_mocap)).first;
        step();
        std::istringstream skipped(it->second.skipped);  // one line each (the session file quotes them as comments)
        for (std::string l; std::getline(skipped, l);) res.lines.push_back("skipped in " + baseName(p) + ": " + l);
      }
      out.push_back(it->second);
    }
    return out;
  }

  void reference() {
    res.reference = fitReference(load(req.reference), res.geometry);
    step();
    res.has_reference = true;
    res.geometry = res.reference.geometry;
    res.gyro.scale_factor = res.reference.gyro_scale;
    const auto& f = res.reference;
    auto& L = res.lines;
    L.push_back("reference (GROUND_TRUTH increments, " + std::to_string(f.windows) + " windows of 0.5 s, " +
                fmt("%.2f", f.distance_m) + " m, " + fmt("%.0f", f.turned_deg) + " deg turned, reference lag " +
                fmt("%+.2f", f.lag_s) + " s): " + names(req.reference));
    if (f.totals)
      L.push_back(
          "  the 0.5 s increments do not determine the fit (1 sigma > 2 %): whole-run totals used (path length, "
          "net heading change; nominal wheel ratio kept)");
    auto sd = [&](double v) { return std::isfinite(v) ? " (+-" + fmt("%.2g", 100 * v) + " %)" : std::string(); };
    L.push_back("  tick scale left " + fmt("%.5f", res.geometry.left_diameter_m / res.nominal.left_diameter_m) +
                sd(f.sd_left) + ", right " + fmt("%.5f", res.geometry.right_diameter_m / res.nominal.right_diameter_m) +
                sd(f.sd_right) + ", separation " + fmt("%.5f", res.geometry.separation_m / res.nominal.separation_m) +
                sd(f.sd_separation) + ", gyro scale " + fmt("%.5f", f.gyro_scale) + sd(f.sd_gyro_scale) +
                (f.totals ? "" : "; 1 sigma from the residuals"));
  }

  void loops() {
    res.loops = fitLoops(load(req.loops), res.geometry, req.assume_closed);
    step();
    res.has_loops = true;
    res.geometry = applyRatio(res.geometry, res.loops.ratio, res.loops.wheelbase);
    auto& L = res.lines;
    L.push_back("loops (least-squares closure of " + std::to_string(res.loops.loops) +
                " loops, mean diameter kept): " + names(req.loops));
    L.push_back("  E_d = D_R/D_L = " + fmt("%.6f", res.loops.ratio) + ", E_b = " + fmt("%.6f", res.loops.wheelbase) +
                "; end residual RMS " + fmt("%.3f", res.loops.rms_before_m) + " m -> " +
                fmt("%.3f", res.loops.rms_after_m) + " m");
    if (res.loops.umbmark)
      L.push_back("  UMBmark closed form (cross-check, not used): E_d = " + fmt("%.6f", res.loops.umb_ratio) +
                  ", E_b = " + fmt("%.6f", res.loops.umb_wheelbase));
  }

  void straights(std::vector<double>& scale_per_run) {
    res.scale = fitDistanceScale(load(req.straights, true), res.geometry, req.straight_length_m, &scale_per_run);
    step();
    res.has_scale = true;
    res.geometry = applyScale(res.geometry, res.scale);
    res.lines.push_back(
        "distance scale " + fmt("%.6f", res.scale) + " (" +
        (req.straight_length_m > 0 ? fmt("%.3f m given", req.straight_length_m) : std::string("GROUND_TRUTH")) +
        "; diameters and separation scaled): " + names(req.straights));
  }

  void turns() {
    res.turns = fitGyroScale(load(req.turns), req.assume_closed);
    step();
    res.has_turns = true;
    res.gyro.scale_factor = res.turns.scale_factor;
    res.lines.push_back("gyro scale " + fmt("%.6f", res.turns.scale_factor) +
                        " (bias-corrected angle vs 360 deg x n or " + "GROUND_TRUTH, mean of " +
                        std::to_string(res.turns.per_run.size()) + " runs): " + names(req.turns));
  }

  void still() {
    auto sessions = load(req.still);
    res.allan = allanFromStandstill(sessions.front());
    step();
    res.has_allan = true;
    res.gyro.arw_rad_per_sqrt_s = res.allan.arw_rad_per_sqrt_s;
    if (res.allan.rrw_radps_per_sqrt_s > 0) res.gyro.rate_random_walk_radps_per_sqrt_s = res.allan.rrw_radps_per_sqrt_s;
    res.lines.push_back("standstill " + fmt("%.0f", res.allan.duration_s) + " s (Allan deviation): ARW " +
                        fmt("%.4g", res.allan.arw_rad_per_sqrt_s) + " rad/sqrt(s), bias instability " +
                        fmt("%.4g", res.allan.bias_instability_radps) + " rad/s at " +
                        fmt("%.3g", res.allan.tau_min_s) + " s, RRW " + fmt("%.4g", res.allan.rrw_radps_per_sqrt_s) +
                        " rad/s/sqrt(s), bias " + fmt("%.4g", res.allan.mean_rate_radps) +
                        " rad/s: " + names(req.still));
    writeAllan(req, res.allan);
  }

  /// Before/after: every session with motion, nominal vs calibrated.
  std::string beforeAfterTable() {
    std::ostringstream t;
    t << "| session | kind | odom nominal | odom calibrated | gyro nominal | gyro calibrated "
         "|\n|---|---|---|---|---|---|\n";
    auto cell = [](double pct, double deg) {
      return std::isfinite(pct) ? fmt("%.3f %%", pct) + " / " + fmt("%+.2f deg", deg) : std::string("n/a");
    };
    std::set<std::string> seen;
    for (const auto* list : {&req.reference, &req.loops, &req.straights, &req.turns}) {
      for (const auto& p : *list) {
        if (!seen.insert(p).second) continue;
        const Session& s = cache.at(p);
        const ErrorRow a = sessionErrors(s, res.nominal, res.nominal_gyro, req.assume_closed);
        const ErrorRow b = sessionErrors(s, res.geometry, res.gyro, req.assume_closed);
        t << "| " << a.log << " | " << a.kind << " | " << cell(a.odom_pct, a.odom_heading_deg) << " | "
          << cell(b.odom_pct, b.odom_heading_deg) << " | " << cell(a.gyro_pct, a.gyro_heading_deg) << " | "
          << cell(b.gyro_pct, b.gyro_heading_deg) << " |\n";
        step();
      }
    }
    return t.str();
  }
};

}  // namespace

Result run(const Request& req) {
  Result res;
  FootConfig foot;
  if (!req.base.empty()) {
    const SessionConfig c = loadSessionConfig(req.base);
    res.nominal = c.estimator.wheels;
    res.nominal_gyro = c.estimator.gyro;
    res.nominal_uncertainty = c.estimator.uncertainty;
    res.nominal_fused = c.estimator.fused;
    foot = c.estimator.foot;
  }
  res.geometry = res.nominal;
  res.gyro = res.nominal_gyro;
  Calibration c(req, res);
  std::vector<double> scale_per_run;
  if (!req.reference.empty()) c.reference();
  if (!req.loops.empty()) c.loops();
  if (!req.straights.empty()) c.straights(scale_per_run);
  if (!req.turns.empty()) c.turns();
  if (req.still.size() > 1) throw ConfigError("command line", "--still", "one standstill session, not several");
  if (!req.still.empty()) c.still();
  auto& L = res.lines;
  if (!L.empty()) {
    // The noise figures from the same sessions, with the calibrated geometry.
    const std::vector<Session> none;
    res.noise = fitNoise(res, req.straights.empty() ? none : c.load(req.straights, true),
                         req.loops.empty() ? none : c.load(req.loops), scale_per_run, req, foot);
    L.insert(L.end(), res.noise.lines.begin(), res.noise.lines.end());
  }
  if (L.empty())
    throw ConfigError("command line", "modes",
                      "nothing to calibrate: give --loop, --straight, --turns, "
                      "--still or --reference sessions");
  res.table = c.beforeAfterTable();
  return res;
}

std::string sessionYaml(const Result& r, const std::string& base_text) {
  SessionConfig fit;
  fit.estimator.wheels = r.geometry;
  fit.estimator.gyro = r.gyro;
  fit.estimator.uncertainty = r.noise.uncertainty;
  fit.estimator.fused = r.noise.fused;
  // The fit's cart: and gyro: first, then the base file's other sections in its order, its estimator's fused: keys
  // replaced by the fitted ones. A base's key under an old name goes: the fit holds its value, under the new name.
  YAML::Node root(YAML::NodeType::Map);
  config::setSection(root, "cart", fit);
  config::setSection(root, "gyro", fit);
  const YAML::Node base = YAML::Load(base_text);
  if (base.IsMap()) {
    for (const auto& kv : base) {
      const std::string k = kv.first.Scalar();
      if (k != "cart" && k != "gyro") root[k] = kv.second;
    }
  }
  for (const config::MovedKey& m : config::movedKeys()) config::eraseKey(root, m.from);
  config::setSection(root, "estimator.fused", fit);
  std::vector<std::string> comments{"Calibrated by mocart-calibrate (docs/tools.md) from:"};
  for (const auto& l : r.lines) comments.push_back("  " + l);
  comments.push_back("cart, gyro and estimator.fused are the fit's" +
                     std::string(base.IsMap() ? "; the other keys are the base session file's" : ""));
  return config::emit(root, comments);
}

}  // namespace mocart::tools::calibrate
