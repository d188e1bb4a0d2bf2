#include "mocart/sim/scenario.hpp"

#include "mocart/core/geometry.hpp"
#include "mocart/sim/rng.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mocart::sim {

namespace {
// Random streams: one per sensor, so each driver can generate its own alone. The scene's markers (sim.scene) have
// their own, so a scene leaves every draw of the subject's markers as it was.
// The extra body markers (sim.mocap.extra_markers) have theirs too, drawn after the scene's.
enum : uint64_t {
  kStreamEncoders = 1,
  kStreamGyro = 2,
  kStreamMocap = 3,
  kStreamScene = 4,
  kStreamBody = 5,
  kStreamGait = 10
};
constexpr double kContactLead = 0.1;  // the heel lands this many step lengths ahead of the pelvis

double minJerk(double u) { return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)); }

// Marker layout on a foot (foot frame: x along the foot, z up from the floor), m.
const Eigen::Vector3d kHeel(-0.06, 0.0, 0.035), kInstep(0.06, 0.0, 0.07), kToe(0.16, 0.0, 0.025);
}  // namespace

ScenarioConfig namedScenario(const std::string& name) {
  ScenarioConfig c;
  c.name = name;
  if (name == "rectangle_cw" || name == "rectangle_ccw") {
    c.path_kind = "rectangle";
    c.clockwise = name == "rectangle_cw";
  } else if (name.rfind("straight", 0) == 0) {
    c.path_kind = "straight";
    if (name.size() > 9 && name[8] == '_' && name.back() == 'm') {
      try {
        c.straight_length_m = std::stod(name.substr(9, name.size() - 10));
      } catch (const std::exception&) {
        throw std::invalid_argument("bad straight scenario length in '" + name + "' (expected e.g. straight_20m)");
      }
      if (!(c.straight_length_m > 0)) throw std::invalid_argument("straight length must be positive: " + name);
    } else if (name != "straight") {
      throw std::invalid_argument("bad straight scenario name '" + name + "' (expected e.g. straight_20m)");
    }
  } else if (name.rfind("running_", 0) == 0) {
    c.path_kind = "straight";
    if (name.size() < 10 || name.back() != 'm') {
      throw std::invalid_argument("bad running scenario name '" + name + "' (expected e.g. running_40m)");
    }
    try {
      c.straight_length_m = std::stod(name.substr(8, name.size() - 9));
    } catch (const std::exception&) {
      throw std::invalid_argument("bad running scenario length in '" + name + "' (expected e.g. running_40m)");
    }
    if (!(c.straight_length_m > 0)) throw std::invalid_argument("running length must be positive: " + name);
    runningGait(c);
  } else if (name == "shuttle") {
    c.path_kind = "straight";
    c.straight_length_m = 10.0;
    c.motion.extra_targets_m = {5.0};
  } else if (name == "file") {
    c.path_kind = "file";
  } else if (parseCalibrationScenario(name, c)) {
    // square_<L>m_cw/ccw (UMBmark) or still_<T>s (Allan deviation): mocart-calibrate's sessions (docs/simulation.md)
  } else {
    throw std::invalid_argument(
        "unknown scenario '" + name +
        "' (expected rectangle_cw, rectangle_ccw, straight_<L>m, running_<L>m, shuttle, file, square_<L>m_cw/ccw or "
        "still_<T>s)");
  }
  return c;
}

bool parseCalibrationScenario(const std::string& name, ScenarioConfig& c) {
  auto number = [&](size_t from, size_t to) {
    double v = 0.0;
    try {
      size_t used = 0;
      v = std::stod(name.substr(from, to - from), &used);
      if (used != to - from) v = 0.0;
    } catch (const std::exception&) {
      v = 0.0;
    }
    if (!(v > 0) || !std::isfinite(v)) throw std::invalid_argument("bad number in scenario '" + name + "'");
    return v;
  };
  const auto ends = [&](const std::string& suffix) {
    return name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (name.rfind("square_", 0) == 0) {
    const bool cw = ends("m_cw");
    if (!cw && !ends("m_ccw")) throw std::invalid_argument("bad square scenario '" + name + "' (square_<L>m_cw/ccw)");
    const double side = number(7, name.size() - (cw ? 4 : 5));
    c.path_kind = "rectangle";
    c.clockwise = cw;
    c.rect_long_m = c.rect_short_m = side;
    return true;
  }
  if (name.rfind("still_", 0) == 0) {
    if (!ends("s")) throw std::invalid_argument("bad standstill scenario '" + name + "' (still_<T>s)");
    c.path_kind = "still";
    c.motion.still_start_s = number(6, name.size() - 1);
    return true;
  }
  return false;
}

void runningGait(ScenarioConfig& c) {
  c.motion.cruise_speed_mps = 3.6;
  c.motion.turn_speed_mps = 3.6;
  c.motion.accel_mps2 = 1.5;
  c.gait.lead_m = 2.0;
  c.gait.step_length_m = 1.3;
  c.gait.swing_steps = 1.3;
  c.gait.swing_clearance_m = 0.12;
  c.gait.slip_travel_m = 0.25;
}

const std::vector<std::string>& Scenario::markerLabels() {
  static const std::vector<std::string> labels{"L_HEEL", "L_INSTEP", "L_TOE", "R_HEEL", "R_INSTEP", "R_TOE", "PELVIS"};
  return labels;
}

std::vector<std::string> Scenario::bodyMarkerLabels(int n) {
  std::vector<std::string> out;
  const int width = n > 99 ? 3 : 2;
  for (int j = 1; j <= n; ++j) {
    std::string num = std::to_string(j);
    out.push_back("BODY_" + std::string(static_cast<size_t>(std::max(0, width - static_cast<int>(num.size()))), '0') +
                  num);
  }
  return out;
}

Scenario::Scenario(ScenarioConfig cfg, uint64_t seed, int64_t start_us)
    : cfg_(std::move(cfg)), seed_(seed), start_us_(start_us) {
  auto checkRate = [](const char* what, double rate, double phase) {
    if (!(rate > 0) || !std::isfinite(rate))
      throw std::invalid_argument(std::string(what) + ".rate_hz must be positive and finite");
    if (!(phase >= 0) || !(phase < 1.0 / rate))
      throw std::invalid_argument(std::string(what) + ".phase_s must be in [0, 1/rate_hz) = [0, " +
                                  std::to_string(1.0 / rate) + ") s");
  };
  checkRate("sim.encoders", cfg_.encoders.rate_hz, cfg_.encoders.phase_s);
  checkRate("sim.gyro", cfg_.gyro.rate_hz, cfg_.gyro.phase_s);
  checkRate("sim.mocap", cfg_.mocap.rate_hz, cfg_.mocap.phase_s);
  if (cfg_.mocap.extra_markers < 0) throw std::invalid_argument("sim.mocap.extra_markers must be >= 0");
  if (cfg_.laps < 1) throw std::invalid_argument("sim.laps must be >= 1");
  body_labels_ = bodyMarkerLabels(cfg_.mocap.extra_markers);
  for (size_t j = 0; j < cfg_.scene.markers.size(); ++j) {
    const std::string& label = cfg_.scene.markers[j].label;
    const auto& subject = markerLabels();
    if (label.empty()) throw std::invalid_argument("scene marker " + std::to_string(j + 1) + " has an empty label");
    if (std::find(subject.begin(), subject.end(), label) != subject.end() ||
        std::find(body_labels_.begin(), body_labels_.end(), label) != body_labels_.end()) {
      throw std::invalid_argument("scene marker '" + label + "' has a subject marker's label");
    }
    for (size_t i = 0; i < j; ++i) {
      if (cfg_.scene.markers[i].label == label)
        throw std::invalid_argument("scene marker '" + label + "' listed twice");
    }
    if (!cfg_.scene.markers[j].world_m.allFinite()) {
      throw std::invalid_argument("scene marker '" + label + "' has a non-finite position");
    }
  }
  if (cfg_.path_kind == "straight")
    path_ = Path::straight(cfg_.straight_length_m);
  else if (cfg_.path_kind == "rectangle")
    path_ = Path::rectangle(cfg_.rect_long_m, cfg_.rect_short_m, cfg_.corner_radius_m, cfg_.clockwise);
  else if (cfg_.path_kind == "file")
    path_ = Path::fromWaypoints(cfg_.waypoints, cfg_.corner_radius_m);
  else if (cfg_.path_kind == "still")
    path_ = Path::straight(1.0);  // never driven: the cart stands still for motion.still_start_s
  else
    throw std::invalid_argument("unknown path kind '" + cfg_.path_kind + "'");
  if (cfg_.laps > 1 && !path_.closed()) {
    throw std::invalid_argument("sim.laps " + std::to_string(cfg_.laps) +
                                " needs a closed path (rectangle or a closed " + "waypoint file); path '" +
                                cfg_.path_kind + "' is open");
  }
  planMotion();

  // Gait: step k (even: left, odd: right) is placed at arc length place_s_[k] of the subject's path.
  const GaitConfig& g = cfg_.gait;
  double max_p = 0.0;
  for (const State& st : grid_) max_p = std::max(max_p, st.s + g.lead_m);
  const int steps = static_cast<int>((max_p - g.lead_m) / g.step_length_m) + 6;
  Rng rng(seed_, kStreamGait);
  // A running gait's swing is longer than a step: the first steps start later so that both feet stand at rest.
  const double first_offset_m = std::max(0.0, (g.swing_steps + kContactLead - 1.0) * g.step_length_m);
  for (int k = 0; k < steps; ++k) {
    place_s_.push_back(k < 2 ? g.lead_m : g.lead_m + (k - 1) * g.step_length_m + first_offset_m);
    slip_.push_back(k < 2 ? 0.0 : std::max(0.0, rng.normal(g.slip_mean_m, g.slip_sd_m)));
    contact_t_.push_back(kNaN);
  }
  // Contact instants (first time the pelvis passes the contact point), for the heel-strike vibration.
  size_t next = 2;
  for (const State& st : grid_) {
    while (next < place_s_.size() && st.s + g.lead_m >= place_s_[next] - kContactLead * g.step_length_m) {
      contact_t_[next++] = st.t;
    }
  }
}

void Scenario::planMotion() {
  const MotionConfig& m = cfg_.motion;
  const double dt = grid_dt_;
  double t = 0, s = 0, v = 0;
  auto push = [&](double yaw_rate) {
    const PathPoint p = pathAt(s);
    grid_.push_back({t, s, v, p.x_m, p.y_m, p.yaw_rad, yaw_rate});
  };
  auto hold = [&](double seconds) {
    const double end = t + seconds;
    while (t + 0.5 * dt < end) {
      t += dt;
      push(0.0);
    }
  };
  push(0.0);
  hold(m.still_start_s);
  if (cfg_.path_kind == "still") return;
  std::vector<double> targets{cfg_.laps > 1 ? cfg_.laps * path_.length() : path_.length()};
  targets.insert(targets.end(), m.extra_targets_m.begin(), m.extra_targets_m.end());
  for (size_t leg = 0; leg < targets.size(); ++leg) {
    const double target = targets[leg];
    const double dir = target >= s ? 1.0 : -1.0;
    for (int guard = 0; guard < 100000000; ++guard) {
      const double remaining = dir * (target - s);
      if (remaining <= 1e-6) break;
      double vmax = m.cruise_speed_mps * (1.0 + m.speed_ripple * std::sin(2 * kPi * s / cfg_.gait.step_length_m));
      const double brake = (v * v - m.turn_speed_mps * m.turn_speed_mps) / (2 * m.accel_mps2);
      const double look = std::max(0.0, brake) + 0.5;
      if (maxAbsCurvature(s, s + dir * look) > 0.0) vmax = std::min(vmax, m.turn_speed_mps);
      const double vstop = std::max(0.02, std::sqrt(2 * m.accel_mps2 * remaining));
      const double vdes = dir * std::min(vmax, vstop);
      v += std::clamp(vdes - v, -m.accel_mps2 * dt, m.accel_mps2 * dt);
      double ds = v * dt;
      if (dir * ds > remaining) ds = dir * remaining;
      const double yaw0 = pathAt(s).yaw_rad;
      s += ds;
      t += dt;
      push((pathAt(s).yaw_rad - yaw0) / dt);
    }
    v = 0.0;
    grid_.back().v = 0.0;
    hold(leg + 1 < targets.size() ? m.pause_between_legs_s : m.still_end_s);
  }
}

double Scenario::duration_s() const { return grid_.back().t; }

PathPoint Scenario::pathAt(double s) const {
  if (cfg_.laps <= 1) return path_.at(s);
  const double L = path_.length();
  const double lap = std::clamp(std::floor(s / L), 0.0, static_cast<double>(cfg_.laps - 1));
  PathPoint p = path_.at(s - lap * L);
  p.yaw_rad += lap * (path_.at(L).yaw_rad - path_.at(0.0).yaw_rad);
  return p;
}

double Scenario::maxAbsCurvature(double s0, double s1) const {
  if (cfg_.laps <= 1) return path_.maxAbsCurvature(s0, s1);
  if (s1 < s0) std::swap(s0, s1);
  const double L = path_.length();
  int lap = static_cast<int>(std::clamp(std::floor(s0 / L), 0.0, static_cast<double>(cfg_.laps - 1)));
  double out = 0.0, a = s0;
  for (;;) {
    const double end = lap < cfg_.laps - 1 ? (lap + 1) * L : s1;
    const double b = std::min(s1, end);
    out = std::max(out, path_.maxAbsCurvature(a - lap * L, b - lap * L));
    if (b >= s1) return out;
    a = b;
    ++lap;
  }
}

Scenario::State Scenario::stateAt(double t) const {
  if (t <= 0) return grid_.front();
  const double f = t / grid_dt_;
  const size_t i = static_cast<size_t>(f);
  if (i + 1 >= grid_.size()) return grid_.back();
  const double u = f - static_cast<double>(i);
  const State& a = grid_[i];
  const State& b = grid_[i + 1];
  auto lerp = [u](double x, double y) { return x + u * (y - x); };
  return {t, lerp(a.s, b.s), lerp(a.v, b.v), lerp(a.x, b.x), lerp(a.y, b.y), lerp(a.yaw, b.yaw), b.yaw_rate};
}

std::vector<Eigen::Vector3d> Scenario::markersWorld(double t, int8_t* stance) const {
  const GaitConfig& g = cfg_.gait;
  const State st = stateAt(t);
  const double p = st.s + g.lead_m;  // pelvis arc length
  const double L = g.step_length_m;
  auto a_of = [&](size_t k) { return k < 2 ? -1e300 : place_s_[k] - kContactLead * L; };
  auto b_of = [&](size_t k) { return a_of(k + 2) - g.swing_steps * L; };
  // Foot reference pose (world x, y, z lift, yaw) at arc position q with lateral side (+1 left, -1 right).
  auto footAt = [&](double q, double side) {
    const PathPoint pp = pathAt(q);
    const double off = 0.5 * g.step_width_m * side;
    return Eigen::Vector4d(pp.x_m - off * std::sin(pp.yaw_rad), pp.y_m + off * std::cos(pp.yaw_rad), 0.0, pp.yaw_rad);
  };
  std::vector<Eigen::Vector3d> out;
  int8_t stance_bits = 0;
  for (int side_i = 0; side_i < 2; ++side_i) {
    const double side = side_i == 0 ? 1.0 : -1.0;
    // The latest step of this foot whose contact the pelvis has passed.
    // (a_of is nondecreasing along each foot's steps: a binary search, for hour-long sessions' thousands of steps)
    size_t k = static_cast<size_t>(side_i);
    size_t hi = place_s_.size() > k ? (place_s_.size() - 1 - k) / 2 : 0;  // the last step index of this foot, in 2s
    size_t lo = 0;
    while (lo < hi) {
      const size_t mid = lo + (hi - lo + 1) / 2;
      if (a_of(k + 2 * mid) <= p)
        lo = mid;
      else
        hi = mid - 1;
    }
    k += 2 * lo;
    Eigen::Vector4d foot;
    double vib = 0.0;
    if (p <= b_of(k)) {
      const double u = std::clamp((p - a_of(k)) / g.slip_travel_m, 0.0, 1.0);
      foot = footAt(place_s_[k] - slip_[k] * (1.0 - u * (2.0 - u)), side);
      stance_bits |= static_cast<int8_t>(side_i == 0 ? 1 : 2);
      if (std::isfinite(contact_t_[k]) && t >= contact_t_[k]) {
        const double d = t - contact_t_[k];
        vib = g.strike_vibration_m * std::exp(-d / g.strike_vibration_decay_s) *
              std::sin(2 * kPi * g.strike_vibration_hz * d);
      }
    } else {
      const double phase = std::clamp((p - b_of(k)) / (a_of(k + 2) - b_of(k)), 0.0, 1.0);
      const Eigen::Vector4d a = footAt(place_s_[k], side);
      const Eigen::Vector4d b = footAt(place_s_[k + 2] - slip_[k + 2], side);
      foot = a + minJerk(phase) * (b - a);
      foot(2) = g.swing_clearance_m * std::sin(kPi * phase);
    }
    const double c = std::cos(foot(3)), s = std::sin(foot(3));
    for (const Eigen::Vector3d& m : {kHeel, kInstep, kToe}) {
      const double fx = m.x() + vib;
      out.emplace_back(foot(0) + c * fx - s * m.y(), foot(1) + s * fx + c * m.y(),
                       m.z() + foot(2) + 0.5 * std::abs(vib));
    }
  }
  const PathPoint pel = pathAt(p);
  out.emplace_back(pel.x_m, pel.y_m, g.pelvis_height_m + 0.02 * std::cos(2 * kPi * p / L));
  if (stance) *stance = stance_bits;
  return out;
}

std::vector<TrueFootfall> Scenario::footfalls() const {
  const GaitConfig& g = cfg_.gait;
  const double L = g.step_length_m;
  // The same contact and lift-off arc positions as markersWorld (a_of, b_of).
  auto a_of = [&](size_t k) { return place_s_[k] - kContactLead * L; };
  auto heelAt = [&](double q, double side) {
    const PathPoint pp = pathAt(q);
    const double off = 0.5 * g.step_width_m * side;
    const double c = std::cos(pp.yaw_rad), s = std::sin(pp.yaw_rad);
    const double x = pp.x_m - off * s, y = pp.y_m + off * c;
    return Eigen::Vector2d(x + c * kHeel.x() - s * kHeel.y(), y + s * kHeel.x() + c * kHeel.y());
  };
  std::vector<TrueFootfall> out;
  std::vector<double> reach(grid_.size());  // the furthest arc length reached up to each grid point
  for (size_t i = 0; i < grid_.size(); ++i) reach[i] = i == 0 ? grid_[0].s : std::max(reach[i - 1], grid_[i].s);
  for (size_t k = 2; k < place_s_.size(); ++k) {
    if (!std::isfinite(contact_t_[k])) continue;
    TrueFootfall f;
    f.side = k % 2 == 0 ? 1 : 2;
    f.contact_s = contact_t_[k];
    const double side = k % 2 == 0 ? 1.0 : -1.0;
    f.heel_m = heelAt(place_s_[k], side);
    f.contact_heel_m = heelAt(place_s_[k] - slip_[k], side);
    if (k + 2 < place_s_.size()) {
      const double lift_p = a_of(k + 2) - g.swing_steps * L;  // b_of(k): the swing of the next step starts
      // The first grid point whose pelvis passes lift_p: the first whose furthest arc length so far does (a binary
      // search, for hour-long sessions).
      const auto it =
          std::partition_point(reach.begin(), reach.end(), [&](double r) { return !(r + g.lead_m > lift_p); });
      if (it != reach.end()) f.lift_s = grid_[static_cast<size_t>(it - reach.begin())].t;
    }
    out.push_back(f);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const TrueFootfall& a, const TrueFootfall& b) { return a.contact_s < b.contact_s; });
  return out;
}

Scenario::EncoderStream::EncoderStream(const Scenario& sc)
    : sc_(sc), rng_(sc.seed_, kStreamEncoders), next_t_(sc.cfg_.encoders.phase_s + sc.tickTime(0, 1.0)) {
  const EncoderModel& e = sc_.cfg_.encoders;
  dl_true_ = sc_.cfg_.nominal.left_diameter_m * (1.0 + e.left_diameter_error);
  dr_true_ = sc_.cfg_.nominal.right_diameter_m * (1.0 + e.right_diameter_error);
  b_true_ = sc_.cfg_.nominal.separation_m * (1.0 + e.separation_error);
  cpr_ = sc_.cfg_.nominal.counts_per_rev;
  slip_ = rng_.normal(0.0, e.turn_slip_sd);
}

bool Scenario::EncoderStream::next(EncoderSample& out) {
  const EncoderModel& e = sc_.cfg_.encoders;
  const std::vector<State>& grid = sc_.grid_;
  while (i_ < grid.size()) {
    if (!grid_done_) {
      grid_done_ = true;
      prev_l_ = ang_l_;
      prev_r_ = ang_r_;
      if (i_ > 0) {
        const double ds = grid[i_].s - grid[i_ - 1].s;
        const double dyaw = grid[i_].yaw - grid[i_ - 1].yaw;
        if (dyaw != 0.0) {
          // Scrubbing in turns: a fractional heading error that wanders with the angle turned.
          const double rho = std::exp(-std::abs(dyaw) / e.turn_slip_corr_rad);
          slip_ = rho * slip_ + std::sqrt(1 - rho * rho) * rng_.normal(0.0, e.turn_slip_sd);
        }
        if (ds != 0.0) {
          const double dyaw_eff = dyaw * (1.0 + slip_);
          const double noise = e.roll_noise_m_per_sqrt_m * std::sqrt(std::abs(ds));
          const double d_left = ds - 0.5 * b_true_ * dyaw_eff + noise * rng_.normal();
          const double d_right = ds + 0.5 * b_true_ * dyaw_eff + noise * rng_.normal();
          ang_l_ += d_left / (0.5 * dl_true_);
          ang_r_ += d_right / (0.5 * dr_true_);
        }
      }
    }
    if (grid[i_].t + 1e-9 >= next_t_) {
      // The latch's true instant: on a grid point (within 1 ns), or between the previous grid point and this one.
      double al = ang_l_, ar = ang_r_;
      if (i_ > 0 && grid[i_].t - next_t_ > 1e-9) {
        const double u = (next_t_ - grid[i_ - 1].t) / (grid[i_].t - grid[i_ - 1].t);
        al = prev_l_ + u * (ang_l_ - prev_l_);
        ar = prev_r_ + u * (ang_r_ - prev_r_);
      }
      out = EncoderSample{};
      out.time_us = sc_.toUs(next_t_);
      out.seq = k_;
      out.left_count = static_cast<int64_t>(std::floor(al / (2 * kPi) * cpr_));
      out.right_count = static_cast<int64_t>(std::floor(ar / (2 * kPi) * cpr_));
      ++k_;
      next_t_ = e.phase_s + sc_.tickTime(k_, e.rate_hz);
      return true;
    }
    ++i_;
    grid_done_ = false;
  }
  return false;
}

std::vector<EncoderSample> Scenario::encoders() const {
  std::vector<EncoderSample> out;
  EncoderStream st(*this);
  EncoderSample s;
  while (st.next(s)) out.push_back(s);
  return out;
}

Scenario::GyroStream::GyroStream(const Scenario& sc) : sc_(sc), rng_(sc.seed_, kStreamGyro) {
  b0_ = rng_.normal(sc_.cfg_.gyro.bias_radps, sc_.cfg_.gyro.bias_sd_radps);
}

bool Scenario::GyroStream::next(GyroSample& out) {
  const GyroModel& m = sc_.cfg_.gyro;
  const double t1 = m.phase_s + sc_.tickTime(k_, m.rate_hz);
  if (!(t1 <= sc_.duration_s() + 1e-9)) return false;
  const double t0 = m.phase_s + sc_.tickTime(k_ - 1, m.rate_hz);
  const double dt = t1 - t0;
  const double dyaw = sc_.stateAt(t1).yaw - sc_.stateAt(t0).yaw;
  const double temp = m.temperature_start_c + m.temperature_rise_c * (1.0 - std::exp(-t1 / m.temperature_tau_s));
  walk_ += m.bias_walk_radps_per_sqrt_s * std::sqrt(dt) * rng_.normal();
  const double bias = b0_ + walk_ + m.bias_temp_coeff_radps_per_c * (temp - m.temperature_start_c);
  const double delta =
      (1.0 + m.scale_error) * dyaw + bias * dt + m.angle_random_walk_rad_per_sqrt_s * std::sqrt(dt) * rng_.normal();
  out = GyroSample{};
  out.time_us = sc_.toUs(t1);
  out.seq = k_ - 1;
  out.delta_angle_rad = delta;
  out.yaw_rate_radps = delta / dt;
  out.dt_s = dt;
  out.valid = true;
  out.temperature_c = temp;
  ++k_;
  return true;
}

std::vector<GyroSample> Scenario::gyro() const {
  std::vector<GyroSample> out;
  GyroStream st(*this);
  GyroSample s;
  while (st.next(s)) out.push_back(s);
  return out;
}

void Scenario::bodyMarkersWorld(const std::vector<Eigen::Vector3d>& subject, double pelvis_yaw,
                                std::vector<Eigen::Vector3d>& out) const {
  // A plausible full-body set from the segments the model has: a third on the trunk (rigid with the pelvis, 5 to
  // 70 cm above it, round an ellipse 24 x 34 cm), a third on each leg (on the line from the hip to the ankle, 15 to
  // 85 % of the way down, 6 cm off it). Golden-ratio spacing spreads them without coinciding.
  const int n = cfg_.mocap.extra_markers;
  out.resize(static_cast<size_t>(n));
  const Eigen::Vector3d fwd(std::cos(pelvis_yaw), std::sin(pelvis_yaw), 0.0);
  const Eigen::Vector3d left(-std::sin(pelvis_yaw), std::cos(pelvis_yaw), 0.0);
  const Eigen::Vector3d up(0.0, 0.0, 1.0);
  const Eigen::Vector3d& pelvis = subject[6];
  const Eigen::Vector3d ankle[2] = {0.5 * (subject[0] + subject[1]), 0.5 * (subject[3] + subject[4])};
  for (int j = 0; j < n; ++j) {
    const int seg = j % 3, r = j / 3;
    const double a = 2.399963 * r;
    auto frac = [](double x) { return x - std::floor(x); };
    if (seg == 0) {
      const double h = 0.05 + 0.65 * frac(0.618034 * r + 0.1);
      out[static_cast<size_t>(j)] = pelvis + 0.12 * std::cos(a) * fwd + 0.17 * std::sin(a) * left + h * up;
    } else {
      const double side = seg == 1 ? 1.0 : -1.0;
      const Eigen::Vector3d hip = pelvis + side * 0.09 * left - 0.08 * up;
      const double f = 0.15 + 0.7 * frac(0.618034 * r + 0.35);
      const double b = a + (seg == 1 ? 0.0 : kPi);
      out[static_cast<size_t>(j)] =
          hip + f * (ankle[seg - 1] - hip) + 0.06 * std::cos(b) * fwd + 0.06 * std::sin(b) * side * left;
    }
  }
}

Scenario::MocapStream::MocapStream(const Scenario& sc)
    : sc_(sc),
      rng_(sc.seed_, kStreamMocap),
      scene_rng_(sc.seed_, kStreamScene),
      body_rng_(sc.seed_, kStreamBody),
      marker_lost_(markerLabels().size(), false),
      scene_lost_(sc.cfg_.scene.markers.size(), false),
      body_lost_(sc.body_labels_.size(), false) {
  const MocapModel& m = sc_.cfg_.mocap;
  dt_ = 1.0 / m.rate_hz;
  a_ = std::exp(-dt_ / m.vibration_corr_s);
}

namespace {
/// What a frame's markers share: the model, the frame interval, the cart's pose and the cameras' shake.
struct FrameShared {
  const MocapModel& m;
  double dt;
  double x, y, yaw;            ///< the cart's pose
  double amp;                  ///< the shake's amplitude (it grows with speed)
  const Eigen::Vector3d& vib;  ///< the shake's direction and size at unit amplitude
};

/// A marker's dropout after the draw u: a lost marker comes back after marker_dropout_mean_s on average, a seen one
/// is lost at marker_dropout_per_s.
bool dropout(bool lost, double u, const FrameShared& f) {
  return lost ? u >= f.dt / f.m.marker_dropout_mean_s : u < f.m.marker_dropout_per_s * f.dt;
}

void hide(Marker& mk) {
  mk.p_m = Eigen::Vector3d::Constant(kNaN);
  mk.residual_m = kNaN;
}

/// A seen marker at p (cart frame): the shake and its own noise added, its residual drawn (from rng, in that order).
void see(Marker& mk, const Eigen::Vector3d& p, const FrameShared& f, Rng& rng) {
  const Eigen::Vector3d noise(rng.normal(), rng.normal(), rng.normal());
  mk.p_m = p + f.amp * f.vib + f.m.still_noise_m * noise;
  mk.residual_m = f.m.residual_m * (1.0 + 0.3 * std::abs(rng.normal()));
}

/// The subject's markers (the feet's three each first): every draw made whether the marker is seen or not, so a
/// dropout leaves the other markers' draws as they were.
void subjectMarkers(MocapFrame& fr, const std::vector<std::string>& labels, const std::vector<Eigen::Vector3d>& world,
                    const bool (&foot_hidden)[2], std::vector<bool>& lost, Rng& rng, const FrameShared& f) {
  for (size_t i = 0; i < labels.size(); ++i) {
    lost[i] = dropout(lost[i], rng.uniform(), f);
    Eigen::Vector3d noise(rng.normal(), rng.normal(), rng.normal());
    const double resid = f.m.residual_m * (1.0 + 0.3 * std::abs(rng.normal()));
    Marker& mk = fr.markers[i];
    mk.label = labels[i];
    mk.id = static_cast<int32_t>(i);
    const bool hidden = lost[i] || (i < 3 && foot_hidden[0]) || (i >= 3 && i < 6 && foot_hidden[1]);
    mk.visible = !hidden;
    if (mk.visible) {
      mk.p_m = worldToCart(f.x, f.y, f.yaw, world[i]) + f.amp * f.vib + f.m.still_noise_m * noise;
      mk.residual_m = resid;
    } else {
      hide(mk);
    }
  }
}

/// The scene's markers from fr.markers[first]: seen when inside the cameras' view and not in a dropout.
void sceneMarkers(MocapFrame& fr, size_t first, const SceneConfig& scene, std::vector<bool>& lost, Rng& rng,
                  const FrameShared& f) {
  for (size_t j = 0; j < scene.markers.size(); ++j) {
    lost[j] = dropout(lost[j], rng.uniform(), f);
    Marker& mk = fr.markers[first + j];
    mk.label = scene.markers[j].label;
    mk.id = static_cast<int32_t>(first + j);
    const Eigen::Vector3d p = worldToCart(f.x, f.y, f.yaw, scene.markers[j].world_m);
    mk.visible = !lost[j] && scene.view.contains(p);
    if (mk.visible) {
      see(mk, p, f, rng);
    } else {
      hide(mk);
    }
  }
}

/// The extra body markers (at body, world frame) from fr.markers[first]: single-marker dropouts like the subject's.
void bodyMarkers(MocapFrame& fr, size_t first, const std::vector<std::string>& labels,
                 const std::vector<Eigen::Vector3d>& body, std::vector<bool>& lost, Rng& rng, const FrameShared& f) {
  for (size_t j = 0; j < labels.size(); ++j) {
    lost[j] = dropout(lost[j], rng.uniform(), f);
    Marker& mk = fr.markers[first + j];
    mk.label = labels[j];
    mk.id = static_cast<int32_t>(first + j);
    mk.visible = !lost[j];
    if (mk.visible) {
      see(mk, worldToCart(f.x, f.y, f.yaw, body[j]), f, rng);
    } else {
      hide(mk);
    }
  }
}
}  // namespace

bool Scenario::MocapStream::next(MocapFrame& fr) {
  const MocapModel& m = sc_.cfg_.mocap;
  const double t = m.phase_s + sc_.tickTime(k_, m.rate_hz);
  if (!(t <= sc_.duration_s() + 1e-9)) return false;
  const auto& labels = markerLabels();
  const size_t n = labels.size();
  const size_t n_scene = sc_.cfg_.scene.markers.size();
  const double dt = dt_, a = a_;
  const State st = sc_.stateAt(t);
  const std::vector<Eigen::Vector3d> world = sc_.markersWorld(t, nullptr);
  for (int i = 0; i < 3; ++i) vib_(i) = a * vib_(i) + std::sqrt(1 - a * a) * rng_.normal();
  const double amp = m.vibration_sd_m * std::min(1.0, std::abs(st.v) / m.vibration_ref_speed_mps);
  for (int f = 0; f < 2; ++f) {
    const double u = rng_.uniform();
    foot_hidden_[f] = foot_hidden_[f] ? u >= dt / m.foot_occlusion_mean_s : u < m.foot_occlusion_per_s * dt;
  }
  fr.time_us = sc_.toUs(t);
  fr.seq = k_;
  fr.frame_number = k_ + 1;
  const size_t nb = sc_.body_labels_.size();
  fr.markers.resize(n + n_scene + nb);
  const FrameShared shared{m, dt, st.x, st.y, st.yaw, amp, vib_};
  subjectMarkers(fr, labels, world, foot_hidden_, marker_lost_, rng_, shared);
  // The scene's own draws; the cameras' shake is the same as the subject's.
  sceneMarkers(fr, n, sc_.cfg_.scene, scene_lost_, scene_rng_, shared);
  // The extra body markers: the same shake, their own draws.
  if (nb > 0) {
    sc_.bodyMarkersWorld(world, sc_.pathAt(st.s + sc_.cfg_.gait.lead_m).yaw_rad, body_);
    bodyMarkers(fr, n + n_scene, sc_.body_labels_, body_, body_lost_, body_rng_, shared);
  }
  ++k_;
  return true;
}

std::vector<MocapFrame> Scenario::mocap() const {
  std::vector<MocapFrame> out;
  MocapStream st(*this);
  MocapFrame fr;
  while (st.next(fr)) out.push_back(fr);
  return out;
}

bool Scenario::TruthStream::next(TruthSample& s) {
  const double rate = sc_.cfg_.truth_rate_hz;
  const double t = sc_.tickTime(k_, rate);
  if (!(t <= sc_.duration_s() + 1e-9)) return false;
  const auto& labels = markerLabels();
  const State st = sc_.stateAt(t);
  s.time_us = sc_.toUs(t);
  s.seq = k_;
  s.x_m = st.x;
  s.y_m = st.y;
  s.yaw_rad = st.yaw;
  s.speed_mps = st.v;
  s.yaw_rate_radps = st.yaw_rate;
  s.distance_m = st.s;
  s.stance = 0;
  const auto world = sc_.markersWorld(t, &s.stance);
  s.markers.resize(world.size());
  for (size_t i = 0; i < world.size(); ++i) {
    Marker& mk = s.markers[i];
    mk.label = labels[i];
    mk.id = static_cast<int32_t>(i);
    mk.p_m = world[i];
    mk.visible = true;
    mk.residual_m = 0.0;
  }
  ++k_;
  return true;
}

std::vector<TruthSample> Scenario::truth() const {
  std::vector<TruthSample> out;
  TruthStream st(*this);
  TruthSample s;
  while (st.next(s)) out.push_back(s);
  return out;
}

}  // namespace mocart::sim
