#include "mocart/config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace mocart {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// One mapping of the file, with the keys read from it remembered so unknown keys can be reported.
class Section {
 public:
  Section(std::string file, YAML::Node node, std::string path)
      : file_(std::move(file)), node_(std::move(node)), path_(std::move(path)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail(path_.empty() ? "(top level)" : path_, "expected a mapping");
  }

  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  [[noreturn]] void fail(const std::string& k, const std::string& what) const { throw ConfigError(file_, k, what); }

  /// The value of key k, or an undefined node (tests false) if the key or the whole section is absent.
  YAML::Node child(const std::string& k) {
    seen_.insert(k);
    if (!node_ || !node_.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& cn = node_;  // const access never inserts the key
    YAML::Node n = cn[k];
    if (n && n.IsNull()) return YAML::Node(YAML::NodeType::Undefined);  // "key:" with no value = not given
    return n;
  }

  Section sub(const std::string& k) { return Section(file_, child(k), key(k)); }

  /// A finite number in [lo, hi] (lo_open: in (lo, hi]); unit is for the message.
  void num(const std::string& k, double& v, double lo, double hi, const char* unit, bool lo_open = false) {
    YAML::Node n = child(k);
    if (!n) return;
    double x;
    try {
      x = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key(k), std::string("expected a number (") + unit + "), got " + describe(n));
    }
    if (!std::isfinite(x) || x < lo || x > hi || (lo_open && x <= lo)) {
      std::ostringstream os;
      os << "expected a number in " << (lo_open ? "(" : "[") << lo << ", " << hi << "] (" << unit << "), got "
         << n.Scalar();
      fail(key(k), os.str());
    }
    v = x;
  }
  /// A number in (0, hi].
  void positive(const std::string& k, double& v, double hi, const char* unit) { num(k, v, 0.0, hi, unit, true); }
  /// A number in [0, hi].
  void nonneg(const std::string& k, double& v, double hi, const char* unit) { num(k, v, 0.0, hi, unit); }
  void integer(const std::string& k, int& v, int lo, int hi) {
    double x = v;
    num(k, x, lo, hi, "integer");
    if (x != std::floor(x)) fail(key(k), "expected an integer, got " + child(k).Scalar());
    v = static_cast<int>(x);
  }
  void flag(const std::string& k, bool& v) {
    YAML::Node n = child(k);
    if (!n) return;
    try {
      v = n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(key(k), "expected true or false, got " + describe(n));
    }
  }
  void text(const std::string& k, std::string& v) {
    YAML::Node n = child(k);
    if (!n) return;
    if (!n.IsScalar()) fail(key(k), "expected a string, got " + describe(n));
    v = n.as<std::string>();
  }
  void choice(const std::string& k, std::string& v, const std::vector<std::string>& allowed) {
    std::string s = v;
    text(k, s);
    for (const auto& a : allowed) {
      if (s == a) {
        v = s;
        return;
      }
    }
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    fail(key(k), "expected one of " + list + ", got '" + s + "'");
  }
  void textList(const std::string& k, std::vector<std::string>& v, bool allow_empty = false) {
    YAML::Node n = child(k);
    if (!n) return;
    if (!n.IsSequence() || (n.size() == 0 && !allow_empty)) {
      fail(key(k), allow_empty ? "expected a list of strings" : "expected a non-empty list of strings");
    }
    std::vector<std::string> out;
    for (const auto& e : n) {
      if (!e.IsScalar()) fail(key(k), "expected a list of strings");
      out.push_back(e.as<std::string>());
    }
    v = out;
  }
  /// A list of finite numbers, each in [lo, hi].
  void numList(const std::string& k, std::vector<double>& v, double lo, double hi, const char* unit) {
    YAML::Node n = child(k);
    if (!n) return;
    if (!n.IsSequence()) fail(key(k), std::string("expected a list of numbers (") + unit + "), got " + describe(n));
    std::vector<double> out;
    for (const auto& e : n) {
      double x = 0;
      try {
        x = e.as<double>();
      } catch (const YAML::Exception&) {
        fail(key(k), std::string("expected a list of numbers (") + unit + "), got " + describe(e) + " in it");
      }
      if (!std::isfinite(x) || x < lo || x > hi) {
        std::ostringstream os;
        os << "expected numbers in [" << lo << ", " << hi << "] (" << unit << "), got " << e.Scalar();
        fail(key(k), os.str());
      }
      out.push_back(x);
    }
    v = out;
  }
  /// A survey CSV named by key k (relative paths from the session file's folder); empty if the key is absent.
  std::vector<FixedMarker> surveyFile(const std::string& k) {
    std::string f;
    text(k, f);
    if (f.empty()) return {};
    std::string path = f;
    if (path[0] != '/') {
      const size_t slash = file_.find_last_of('/');
      if (slash != std::string::npos) path = file_.substr(0, slash + 1) + f;
    }
    std::ifstream in(path);
    if (!in) fail(key(k), "cannot open the survey file '" + path + "'");
    std::stringstream ss;
    ss << in.rdbuf();
    try {
      return parseSurvey(ss.str());
    } catch (const std::invalid_argument& e) {
      fail(key(k), path + ": " + e.what());
    }
  }
  /// Every key present must have been read.
  void finish() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) {
        fail(path_.empty() ? "(top level)" : path_, "a key that is not a plain name (" + describe(kv.first) +
                                                        ") at line " + std::to_string(kv.first.Mark().line + 1));
      }
      const std::string k = kv.first.Scalar();
      if (!seen_.count(k)) fail(key(k), "unknown key (see docs/config.md for the keys of this section)");
    }
  }

 private:
  /// What a node is, for messages: 'text' for a scalar, else its kind and line.
  static std::string describe(const YAML::Node& n) {
    if (n.IsScalar()) return "'" + n.Scalar() + "'";
    const std::string at = " (line " + std::to_string(n.Mark().line + 1) + ")";
    if (n.IsSequence()) return "a list" + at;
    if (n.IsMap()) return "a mapping" + at;
    return "nothing";
  }
  std::string file_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> seen_;
};

Method methodFromName(Section& s, const std::string& k, const std::string& name) {
  if (const MethodInfo* m = methodByName(name)) return m->id;
  std::string known;
  for (const MethodInfo& m : methods()) known += (known.empty() ? "" : ", ") + std::string(m.name);
  s.fail(s.key(k), "expected one of " + known + "; got '" + name + "'");
}

void readCart(Section s, WheelGeometry& g) {
  s.positive("left_wheel_diameter_m", g.left_diameter_m, 5, "m");
  s.positive("right_wheel_diameter_m", g.right_diameter_m, 5, "m");
  s.positive("counts_per_rev", g.counts_per_rev, 1e8, "ticks per revolution");
  s.positive("wheel_separation_m", g.separation_m, 10, "m");
  s.finish();
}

void readGyroCalibration(Section s, GyroCalibration& g) {
  s.num("scale_factor", g.scale_factor, 0.5, 2.0, "true rate / (measured rate - bias)");
  s.positive("arw_rad_per_sqrt_s", g.arw_rad_per_sqrt_s, 1.0, "rad/sqrt(s)");
  s.positive("rate_random_walk_radps_per_sqrt_s", g.rate_random_walk_radps_per_sqrt_s, 1.0, "rad/s/sqrt(s)");
  s.positive("turn_on_bias_sd_radps", g.turn_on_bias_sd_radps, 1.0, "rad/s");
  s.finish();
}

void readView(Section& s, MocapView& v) {
  s.num("view_min_x_m", v.min_x_m, -100, 100, "m");
  s.num("view_max_x_m", v.max_x_m, -100, 100, "m");
  s.positive("view_half_width_m", v.half_width_m, 100, "m");
  s.num("view_max_z_m", v.max_z_m, -100, 100, "m");
  if (!(v.max_x_m > v.min_x_m)) s.fail(s.key("view_max_x_m"), "expected more than view_min_x_m");
}

void readFiducials(Section s, FiducialConfig& f) {
  f.markers = s.surveyFile("survey_file");
  s.positive("position_sd_m", f.position_sd_m, 10, "m");
  s.positive("gate_sigma", f.gate_sigma, 100, "standard deviations");
  s.nonneg("min_interval_s", f.min_interval_s, 3600, "s");
  s.flag("use_fixes", f.use_fixes);
  readView(s, f.view);
  s.nonneg("view_margin_m", f.view_margin_m, 100, "m");
  s.nonneg("shake_sd_m", f.shake_sd_m, 10, "m");
  s.finish();
}

void readVibration(Section s, VibrationConfig& v) {
  s.flag("enabled", v.enabled);
  s.textList("stationary_labels", v.stationary_labels, true);
  s.positive("highpass_s", v.highpass_s, 100, "s");
  s.integer("min_references", v.min_references, 1, 1000);
  s.finish();
}

void readClosedPath(Section s, ClosedPathConfig& c) {
  s.choice("mode", c.mode, {"auto", "closed", "open"});
  s.positive("position_sd_m", c.position_sd_m, 100, "m");
  s.positive("heading_sd_deg", c.heading_sd_deg, 180, "deg");
  s.choice("heading", c.heading, {"auto", "same", "free"});
  s.positive("heading_gate_sigma", c.heading_gate_sigma, 100, "standard deviations");
  s.positive("detect_radius_m", c.detect_radius_m, 1000, "m");
  s.nonneg("detect_min_distance_m", c.detect_min_distance_m, 1e6, "m");
  s.nonneg("detect_still_s", c.detect_still_s, 3600, "s");
  s.finish();
}

void readEstimator(Section s, EstimatorConfig& e) {
  std::string m = methodName(e.markers_method);
  s.text("markers_method", m);
  e.markers_method = methodFromName(s, "markers_method", m);
  if (methodInfo(e.markers_method)->offline_only) {
    s.fail(s.key("markers_method"), "'" + m +
                                        "' exists only at the end of a recorded session (mocart-offline), so it " +
                                        "cannot place the live markers; choose a live method (mocart-offline places " +
                                        "MARKERS_WORLD_SMOOTHED with the smoothed variant of this one)");
  }
  s.positive("stale_timeout_s", e.stale_timeout_s, 3600, "s");
  s.nonneg("reorder_window_s", e.reorder_window_s, 60, "s");
  s.nonneg("period_margin", e.period_margin, 1, "fraction of a stream's shortest recent interval");
  s.nonneg("gyro_min_still_s", e.gyro_bias.min_still_s, 3600, "s");
  s.positive("checkpoint_interval_s", e.checkpoint_interval_s, 3600, "s");
  s.positive("resume_max_gap_s", e.resume_max_gap_s, 86400, "s");
  std::vector<std::string> inputs;
  std::string known;
  for (const InputInfo& i : kInputs) {
    if (i.expected_by_default) inputs.push_back(i.name);
    known += (known.empty() ? "" : ", ") + std::string(i.name);
  }
  s.textList("inputs", inputs);
  e.expected.fill(false);
  for (const auto& in : inputs) {
    const InputInfo* i = inputByName(in);
    if (!i) s.fail(s.key("inputs"), "expected a list of " + known + "; got '" + in + "'");
    e.expected[static_cast<int>(i->stream)] = true;
  }
  Section f = s.sub("foot");
  f.textList("left_markers", e.foot.left_markers);
  f.textList("right_markers", e.foot.right_markers);
  f.positive("stance_max_height_m", e.foot.stance_max_height_m, 2, "m");
  f.nonneg("switch_margin_m", e.foot.switch_margin_m, 1, "m");
  f.nonneg("double_support_dz_m", e.foot.double_support_dz_m, 1, "m");
  f.positive("max_frame_gap_s", e.foot.max_frame_gap_s, 3600, "s");
  f.nonneg("occlusion_hold_s", e.foot.occlusion_hold_s, 3600, "s");
  f.integer("max_consecutive_rejects", e.foot.max_consecutive_rejects, 1, 1000000);
  f.integer("trust_after_accepted", e.foot.trust_after_accepted, 0, 1000000);
  f.nonneg("settle_s", e.foot.settle_s, 10, "s");
  f.nonneg("settle_stance_fraction", e.foot.settle_stance_fraction, 1, "fraction of the previous stance");
  f.nonneg("flight_settle_stance_fraction", e.foot.flight_settle_stance_fraction, 1, "fraction of the previous stance");
  f.nonneg("roll_sd_gain", e.foot.roll_sd_gain, 100, "s.d. per m/s of marker speed spread");
  f.positive("roll_max_spread_mps", e.foot.roll_max_spread_mps, 100, "m/s");
  f.nonneg("roll_max_spread_speed_fraction", e.foot.roll_max_spread_speed_fraction, 10, "of the foot's speed");
  f.positive("lift_margin_m", e.foot.lift_margin_m, 1, "m");
  f.integer("init_measurements", e.foot.init_measurements, 1, 10000);
  f.positive("init_spread_mps", e.foot.init_spread_mps, 100, "m/s");
  Section k = f.sub("kalman");
  k.positive("accel_noise_mps2", e.foot.kalman.accel_noise_mps2, 100, "m/s^2");
  k.positive("speed_meas_noise_mps", e.foot.kalman.speed_meas_noise_mps, 100, "m/s");
  k.positive("gate_sigma", e.foot.kalman.gate_sigma, 100, "standard deviations");
  k.positive("initial_speed_sd_mps", e.foot.kalman.initial_speed_sd_mps, 100, "m/s");
  k.finish();
  f.finish();
  Section fu = s.sub("fused");
  fu.nonneg("roll_noise_m_per_sqrt_m", e.fused.roll_noise_m_per_sqrt_m, 1, "m/sqrt(m)");
  fu.nonneg("scrub_fraction", e.fused.scrub_fraction, 1, "fraction");
  fu.positive("foot_speed_noise_mps", e.fused.foot_speed_noise_mps, 100, "m/s");
  fu.num("foot_speed_bias", e.fused.foot_speed_bias, -0.5, 0.5, "fraction");
  fu.nonneg("foot_speed_bias_sd", e.fused.foot_speed_bias_sd, 0.5, "fraction");
  fu.positive("zupt_still_s", e.fused.zupt_still_s, 3600, "s");
  fu.nonneg("wheel_scale_sd", e.fused.wheel_scale_sd, 0.5, "fraction");
  fu.nonneg("gyro_scale_sd", e.fused.gyro_scale_sd, 0.5, "fraction");
  fu.nonneg("diameter_ratio_sd", e.fused.diameter_ratio_sd, 0.5, "fraction");
  fu.nonneg("separation_sd", e.fused.separation_sd, 0.5, "fraction");
  fu.finish();
  Section g = s.sub("gate");
  g.positive("max_lead_s", e.gate.max_lead_s, 3600, "s");
  g.positive("max_lag_s", e.gate.max_lag_s, 3600, "s");
  int jump = static_cast<int>(e.gate.max_seq_jump);
  g.integer("max_seq_jump", jump, 1, 100000000);
  e.gate.max_seq_jump = jump;
  g.integer("confirm_samples", e.gate.confirm_samples, 1, 1000);
  g.finish();
  Section l = s.sub("limits");
  l.positive("max_speed_mps", e.limits.max_speed_mps, 1000, "m/s");
  l.positive("max_yaw_rate_radps", e.limits.max_yaw_rate_radps, 1000, "rad/s");
  l.positive("max_marker_range_m", e.limits.max_marker_range_m, 1e6, "m");
  l.integer("rebase_after", e.limits.rebase_after, 1, 1000);
  l.finish();
  readVibration(s.sub("vibration"), e.vibration);
  readClosedPath(s.sub("closed_path"), e.closed_path);
  s.finish();
}

void readSim(Section s, sim::ScenarioConfig& c) {
  // The simulated cart as built, independent of what `cart:` tells the estimator; the truth adds sim.encoders' errors.
  readCart(s.sub("cart"), c.nominal);
  s.positive("truth_rate_hz", c.truth_rate_hz, 1000, "Hz");
  s.integer("laps", c.laps, 1, 10000);
  s.positive("corner_radius_m", c.corner_radius_m, 100, "m");
  s.positive("rect_long_m", c.rect_long_m, 10000, "m");
  s.positive("rect_short_m", c.rect_short_m, 10000, "m");
  Section m = s.sub("motion");
  m.positive("cruise_speed_mps", c.motion.cruise_speed_mps, 10, "m/s");
  m.positive("turn_speed_mps", c.motion.turn_speed_mps, 10, "m/s");
  m.positive("accel_mps2", c.motion.accel_mps2, 100, "m/s^2");
  m.nonneg("still_start_s", c.motion.still_start_s, 3600, "s");
  m.nonneg("still_end_s", c.motion.still_end_s, 3600, "s");
  m.num("speed_ripple", c.motion.speed_ripple, 0.0, 0.5, "fraction");
  m.nonneg("pause_between_legs_s", c.motion.pause_between_legs_s, 3600, "s");
  m.finish();
  Section g = s.sub("gait");
  g.nonneg("lead_m", c.gait.lead_m, 10, "m");
  g.positive("step_length_m", c.gait.step_length_m, 5, "m");
  g.nonneg("step_width_m", c.gait.step_width_m, 2, "m");
  g.nonneg("swing_clearance_m", c.gait.swing_clearance_m, 1, "m");
  g.nonneg("slip_mean_m", c.gait.slip_mean_m, 1, "m");
  g.nonneg("slip_sd_m", c.gait.slip_sd_m, 1, "m");
  g.positive("slip_travel_m", c.gait.slip_travel_m, 5, "m");
  g.nonneg("strike_vibration_m", c.gait.strike_vibration_m, 0.1, "m");
  g.positive("strike_vibration_hz", c.gait.strike_vibration_hz, 1000, "Hz");
  g.positive("strike_vibration_decay_s", c.gait.strike_vibration_decay_s, 10, "s");
  g.positive("pelvis_height_m", c.gait.pelvis_height_m, 3, "m");
  g.positive("swing_steps", c.gait.swing_steps, 1.9, "step lengths of pelvis travel");
  g.finish();
  Section e = s.sub("encoders");
  e.num("rate_hz", c.encoders.rate_hz, 1.0, 1000.0, "Hz");
  e.num("phase_s", c.encoders.phase_s, 0.0, 1.0, "s");
  if (!(c.encoders.phase_s < 1.0 / c.encoders.rate_hz)) {
    std::ostringstream os;
    os << "expected 0 <= phase_s < 1/rate_hz = " << 1.0 / c.encoders.rate_hz << " s (one period), got "
       << c.encoders.phase_s;
    e.fail(e.key("phase_s"), os.str());
  }
  e.num("left_diameter_error", c.encoders.left_diameter_error, -0.5, 0.5, "fraction");
  e.num("right_diameter_error", c.encoders.right_diameter_error, -0.5, 0.5, "fraction");
  e.num("separation_error", c.encoders.separation_error, -0.5, 0.5, "fraction");
  e.nonneg("turn_slip_sd", c.encoders.turn_slip_sd, 1, "fraction");
  e.positive("turn_slip_corr_rad", c.encoders.turn_slip_corr_rad, 100, "rad");
  e.nonneg("roll_noise_m_per_sqrt_m", c.encoders.roll_noise_m_per_sqrt_m, 1, "m/sqrt(m)");
  e.finish();
  Section y = s.sub("gyro");
  y.num("rate_hz", c.gyro.rate_hz, 1.0, 1000.0, "Hz");
  y.num("phase_s", c.gyro.phase_s, 0.0, 1.0, "s");
  if (!(c.gyro.phase_s < 1.0 / c.gyro.rate_hz)) {
    std::ostringstream os;
    os << "expected 0 <= phase_s < 1/rate_hz = " << 1.0 / c.gyro.rate_hz << " s (one period), got " << c.gyro.phase_s;
    y.fail(y.key("phase_s"), os.str());
  }
  y.num("bias_radps", c.gyro.bias_radps, -1.0, 1.0, "rad/s");
  y.nonneg("bias_sd_radps", c.gyro.bias_sd_radps, 1, "rad/s");
  y.nonneg("bias_walk_radps_per_sqrt_s", c.gyro.bias_walk_radps_per_sqrt_s, 1, "rad/s/sqrt(s)");
  y.nonneg("angle_random_walk_rad_per_sqrt_s", c.gyro.angle_random_walk_rad_per_sqrt_s, 1, "rad/sqrt(s)");
  y.num("scale_error", c.gyro.scale_error, -0.5, 0.5, "fraction");
  y.num("temperature_start_c", c.gyro.temperature_start_c, -60, 120, "deg C");
  y.num("temperature_rise_c", c.gyro.temperature_rise_c, -50, 50, "deg C");
  y.positive("temperature_tau_s", c.gyro.temperature_tau_s, 1e6, "s");
  y.num("bias_temp_coeff_radps_per_c", c.gyro.bias_temp_coeff_radps_per_c, -0.01, 0.01, "rad/s/C");
  y.finish();
  Section o = s.sub("mocap");
  o.num("rate_hz", c.mocap.rate_hz, 1.0, 2000.0, "Hz");
  o.num("phase_s", c.mocap.phase_s, 0.0, 1.0, "s");
  if (!(c.mocap.phase_s < 1.0 / c.mocap.rate_hz)) {
    std::ostringstream os;
    os << "expected 0 <= phase_s < 1/rate_hz = " << 1.0 / c.mocap.rate_hz << " s (one period), got " << c.mocap.phase_s;
    o.fail(o.key("phase_s"), os.str());
  }
  o.integer("extra_markers", c.mocap.extra_markers, 0, 500);
  o.nonneg("still_noise_m", c.mocap.still_noise_m, 1, "m");
  o.nonneg("vibration_sd_m", c.mocap.vibration_sd_m, 1, "m");
  o.positive("vibration_ref_speed_mps", c.mocap.vibration_ref_speed_mps, 10, "m/s");
  o.positive("vibration_corr_s", c.mocap.vibration_corr_s, 10, "s");
  o.nonneg("marker_dropout_per_s", c.mocap.marker_dropout_per_s, 1000, "1/s");
  o.positive("marker_dropout_mean_s", c.mocap.marker_dropout_mean_s, 3600, "s");
  o.nonneg("foot_occlusion_per_s", c.mocap.foot_occlusion_per_s, 1000, "1/s");
  o.positive("foot_occlusion_mean_s", c.mocap.foot_occlusion_mean_s, 3600, "s");
  o.nonneg("residual_m", c.mocap.residual_m, 1, "m");
  o.finish();
  Section sc = s.sub("scene");
  c.scene.markers = sc.surveyFile("markers_file");
  readView(sc, c.scene.view);
  sc.finish();
  s.finish();
}

void readDrivers(Section s, DriversConfig& d) {
  Section g = s.sub("gyro");
  g.choice("protocol", d.gyro.protocol, {"kvh_format_a", "dsp3000"});
  g.text("device", d.gyro.device);
  g.integer("baud", d.gyro.baud, 0, 4000000);
  g.nonneg("rate_hz", d.gyro.rate_hz, 100000, "Hz");
  g.choice("output", d.gyro.output, {"rate", "delta_angle"});
  g.choice("units", d.gyro.units, {"rad", "deg"});
  g.choice("axis", d.gyro.axis, {"x", "y", "z"});
  g.num("sign", d.gyro.sign, -1, 1, "+1 or -1");
  if (d.gyro.sign != 1 && d.gyro.sign != -1) g.fail(g.key("sign"), "expected +1 or -1");
  g.choice("dsp3000_mode", d.gyro.dsp3000_mode, {"rate", "incremental", "integrated"});
  g.flag("zero_on_start", d.gyro.zero_on_start);
  g.num("max_clock_drift", d.gyro.max_clock_drift, 0, 0.01, "(fraction)");
  g.flag("raw_capture", d.gyro.raw_capture);
  g.finish();
  Section e = s.sub("encoders");
  e.choice("source", d.encoders.source, {"serial", "linux_counter"});
  e.text("device", d.encoders.device);
  e.integer("baud", d.encoders.baud, 1, 4000000);
  e.text("counter_dir", d.encoders.counter_dir);
  e.text("left_count", d.encoders.left_count);
  e.text("right_count", d.encoders.right_count);
  e.text("chardev", d.encoders.chardev);
  e.positive("poll_hz", d.encoders.poll_hz, 10000, "Hz");
  e.integer("left_sign", d.encoders.left_sign, -1, 1);
  e.integer("right_sign", d.encoders.right_sign, -1, 1);
  if (d.encoders.left_sign == 0) e.fail(e.key("left_sign"), "expected +1 or -1");
  if (d.encoders.right_sign == 0) e.fail(e.key("right_sign"), "expected +1 or -1");
  e.num("max_clock_drift", d.encoders.max_clock_drift, 0, 0.01, "fraction");
  e.flag("raw_capture", d.encoders.raw_capture);
  e.finish();
  Section m = s.sub("mocap");
  m.choice("source", d.mocap.source, {"qtm", "c3d", "trc"});
  m.text("host", d.mocap.host);
  m.integer("port", d.mocap.port, 1, 65535);
  m.choice("component", d.mocap.component, {"3d", "3dres", "3dnolabels"});
  m.text("file", d.mocap.file);
  m.nonneg("file_speed", d.mocap.file_speed, 1000, "factor");
  m.choice("file_units", d.mocap.file_units, {"auto", "mm", "m"});
  std::vector<double> rpy(d.mocap.rotation_rpy_deg.begin(), d.mocap.rotation_rpy_deg.end());
  m.numList("rotation_rpy_deg", rpy, -360, 360, "deg");
  std::vector<double> tr(d.mocap.translation_m.begin(), d.mocap.translation_m.end());
  m.numList("translation_m", tr, -1000, 1000, "m");
  if (rpy.size() != 3) m.fail(m.key("rotation_rpy_deg"), "expected three numbers [roll, pitch, yaw] in deg");
  if (tr.size() != 3) m.fail(m.key("translation_m"), "expected three numbers [x, y, z] in m");
  for (int i = 0; i < 3; ++i) d.mocap.rotation_rpy_deg[i] = rpy[i], d.mocap.translation_m[i] = tr[i];
  m.num("max_clock_drift", d.mocap.max_clock_drift, 0, 0.01, "fraction");
  m.flag("raw_capture", d.mocap.raw_capture);
  m.finish();
  s.finish();
}

}  // namespace

SessionConfig loadSessionConfig(const std::string& path) {
  SessionConfig cfg;
  cfg.source_file = path;
  if (path.empty()) return cfg;
  YAML::Node root;
  {
    std::ifstream probe(path);
    if (!probe) throw ConfigError(path, "(file)", "cannot open the file");
  }
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    std::string where;
    if (!e.mark.is_null()) {
      where = " at line " + std::to_string(e.mark.line + 1) + ", column " + std::to_string(e.mark.column + 1);
    }
    throw ConfigError(path, "(file)", "not valid YAML" + where + ": " + e.msg);
  }
  Section top(path, root, "");
  readCart(top.sub("cart"), cfg.estimator.wheels);
  readGyroCalibration(top.sub("gyro"), cfg.estimator.gyro);
  readEstimator(top.sub("estimator"), cfg.estimator);
  readFiducials(top.sub("fiducials"), cfg.estimator.fiducials);
  readSim(top.sub("sim"), cfg.sim);
  readDrivers(top.sub("drivers"), cfg.drivers);
  Section l = top.sub("lcm");
  l.text("url", cfg.lcm_url);
  l.finish();
  top.finish();
  return cfg;
}

sim::ScenarioConfig scenarioFor(const std::string& name, const SessionConfig& session,
                                const std::string& waypoints_file) {
  sim::ScenarioConfig named;
  try {
    named = sim::namedScenario(name);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("(command line)", "--sim", e.what());
  }
  sim::ScenarioConfig c = session.sim;
  c.name = named.name;
  c.path_kind = named.path_kind;
  c.clockwise = named.clockwise;
  c.straight_length_m = named.straight_length_m;
  c.motion.extra_targets_m = named.motion.extra_targets_m;
  if (sim::ScenarioConfig probe; sim::parseCalibrationScenario(name, probe)) {  // mocart-calibrate's scenarios
    if (probe.path_kind == "rectangle") c.rect_long_m = c.rect_short_m = probe.rect_long_m;
    if (probe.path_kind == "still") c.motion.still_start_s = probe.motion.still_start_s;
  }
  // A running scenario is a gait and a push speed: they replace the session's walking ones (docs/simulation.md).
  if (name.rfind("running_", 0) == 0) sim::runningGait(c);
  if (c.laps > 1 && (c.path_kind == "straight" || c.path_kind == "still")) {
    throw ConfigError(
        session.source_file.empty() ? "(defaults)" : session.source_file, "sim.laps",
        "expected 1 for scenario '" + name + "' (" + std::to_string(c.laps) +
            " laps need a closed path: rectangle_cw, rectangle_ccw, square_<L>m_cw/ccw or a closed file)");
  }
  if (c.path_kind == "file") {
    if (waypoints_file.empty()) throw ConfigError("(command line)", "--path-file", "scenario 'file' needs --path-file");
    std::ifstream in(waypoints_file);
    if (!in) throw ConfigError(waypoints_file, "(file)", "cannot open the path file");
    std::string line;
    int lineno = 0;
    while (std::getline(in, line)) {
      ++lineno;
      if (line.empty() || line[0] == '#') continue;
      for (char& ch : line)
        if (ch == ',') ch = ' ';
      std::istringstream is(line);
      double x, y;
      if (!(is >> x >> y)) {
        if (lineno == 1) continue;  // a header line
        throw ConfigError(waypoints_file, "line " + std::to_string(lineno), "expected 'x_m,y_m'");
      }
      c.waypoints.emplace_back(x, y);
    }
    if (c.waypoints.size() < 2) throw ConfigError(waypoints_file, "(file)", "expected at least two waypoints");
  }
  return c;
}

}  // namespace mocart
