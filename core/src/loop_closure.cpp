#include "mocart/core/loop_closure.hpp"

#include "mocart/core/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace mocart {

namespace {
constexpr double kStillSpeedMps = 1e-3;  // a pose slower than this stands still
constexpr double kDegToRad = kPi / 180.0;
/// The columns of a step's noise Jacobian: the noise on the distance and on the heading change.
enum StepNoise : int { kStepNoiseDs = 0, kStepNoiseDyaw = 1 };

/// v with `decimals` decimals (core has no stdio).
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "nan";
  const double scale = std::pow(10.0, decimals);
  const int64_t q = std::llround(std::abs(v) * scale);
  const int64_t whole = q / static_cast<int64_t>(scale), frac = q % static_cast<int64_t>(scale);
  std::string f = std::to_string(frac);
  if (decimals > 0)
    f = "." + std::string(static_cast<size_t>(decimals) - std::min(f.size(), size_t(decimals)), '0') + f;
  return (v < 0 && q != 0 ? "-" : "") + std::to_string(whole) + (decimals > 0 ? f : "");
}
}  // namespace

TrackEnd trackEnd(const std::vector<CartPose>& track) {
  TrackEnd e;
  if (track.size() < 2) return e;
  const CartPose& first = track.front();
  size_t last = track.size();
  for (size_t i = track.size(); i-- > 1;) {
    if (track[i].valid) {
      last = i;
      break;
    }
  }
  for (size_t i = 1; i < track.size(); ++i) e.travel_m += std::abs(track[i].distance_m - track[i - 1].distance_m);
  if (last == track.size()) return e;
  e.valid = true;
  e.gap_m = std::hypot(track[last].x_m - first.x_m, track[last].y_m - first.y_m);
  size_t j = track.size() - 1;
  while (j > 0 && std::abs(track[j].forward_speed_mps) < kStillSpeedMps) --j;
  e.still_end_s = 1e-6 * static_cast<double>(track.back().time_us - track[j].time_us);
  return e;
}

ClosedPathDecision decideClosedPath(const ClosedPathConfig& c, const TrackEnd& end) {
  using R = ClosedPathReason;
  if (c.mode == "open") return {false, R::kModeOpen};
  const bool detect = c.mode != "closed" && !c.session_closed.has_value();
  bool closed = c.mode == "closed" || (c.session_closed.has_value() && *c.session_closed);
  R why = c.mode == "closed" ? R::kModeClosed : R::kSessionClosed;
  if (detect) {
    closed = end.valid && end.gap_m <= c.detect_radius_m && end.travel_m >= c.detect_min_distance_m &&
             end.still_end_s >= c.detect_still_s;
    why = closed ? R::kDetected : R::kNotDetected;
  } else if (!closed) {
    why = R::kSessionOpen;
  }
  if (closed && !end.valid) return {false, R::kNoValidTrack};
  return {closed, why};
}

std::string describeClosedPath(const ClosedPathDecision& d, const TrackEnd& end, const ClosedPathConfig& c) {
  const std::string figures = "its end " + fixed(end.gap_m, 3) + " m from the start after " + fixed(end.travel_m, 1) +
                              " m travelled, still " + fixed(end.still_end_s, 1) + " s at the end";
  switch (d.reason) {
    case ClosedPathReason::kModeOpen: return "open: estimator.closed_path.mode is open";
    case ClosedPathReason::kModeClosed: return "closed: estimator.closed_path.mode is closed";
    case ClosedPathReason::kSessionClosed:
      return "closed: SESSION_INFO says the path is closed (estimator.closed_path.mode auto)";
    case ClosedPathReason::kSessionOpen:
      return "open: SESSION_INFO says the path is open (estimator.closed_path.mode auto)";
    case ClosedPathReason::kDetected: return "closed: detected (no SESSION_INFO), " + figures;
    case ClosedPathReason::kNotDetected:
      return "open: not detected (no SESSION_INFO), " + figures + "; closed needs the end within detect_radius_m " +
             fixed(c.detect_radius_m, 2) + " m after at least detect_min_distance_m " +
             fixed(c.detect_min_distance_m, 1) + " m, still for detect_still_s " + fixed(c.detect_still_s, 1) + " s";
    case ClosedPathReason::kNoValidTrack: return "not corrected: closed, but the method has no valid pose";
  }
  return "?";
}

void appendClosedPathCounters(const std::string& method, const ClosedPathOutcome& o, NamedCounters& out) {
  if (!o.finished) return;
  out.emplace_back(method + "_closed_poses", o.poses);
  out.emplace_back(method + "_closed_end_gap_mm", o.end.valid ? std::llround(o.end.gap_m * 1e3) : -1);
  out.emplace_back(method + "_closed_travel_m", std::llround(o.end.travel_m));
  out.emplace_back(method + "_closed_still_end_ms", std::llround(o.end.still_end_s * 1e3));
  if (!o.poses) return;
  const auto mdeg = [](double rad) { return std::isfinite(rad) ? std::llround(rad / kDegToRad * 1e3) : int64_t{0}; };
  out.emplace_back(method + "_closed_heading", o.heading.same ? 1 : 0);
  out.emplace_back(method + "_closed_heading_reason", static_cast<int64_t>(o.heading.reason));
  out.emplace_back(method + "_closed_turn_mdeg", mdeg(o.heading.turn_rad));
  out.emplace_back(method + "_closed_heading_gap_mdeg", mdeg(o.heading.gap_rad));
  out.emplace_back(method + "_closed_heading_sd_mdeg", mdeg(o.heading.sd_rad));
  out.emplace_back(method + "_closed_heading_gate_csd",
                   std::isfinite(o.heading.gate_sigma) ? std::llround(o.heading.gate_sigma * 100) : int64_t{0});
}

ClosedPathOutcome closedPathOutcomeFromCounters(const std::string& method, const NamedCounters& counters) {
  ClosedPathOutcome o;
  o.end.valid = true;
  for (const auto& [k, v] : counters) {
    if (k.compare(0, method.size() + 8, method + "_closed_") != 0) continue;
    const std::string f = k.substr(method.size() + 8);
    const double d = static_cast<double>(v);
    if (f == "poses") o.finished = true, o.poses = v;
    if (f == "end_gap_mm") o.end.valid = v >= 0, o.end.gap_m = 1e-3 * d;
    if (f == "travel_m") o.end.travel_m = d;
    if (f == "still_end_ms") o.end.still_end_s = 1e-3 * d;
    if (f == "heading") o.heading.same = v == 1;
    if (f == "heading_reason" && v >= 0 && v <= static_cast<int64_t>(HeadingClosure::kNotDetected))
      o.heading.reason = static_cast<HeadingClosure>(v);
    if (f == "turn_mdeg") o.heading.turn_rad = 1e-3 * d * kDegToRad;
    if (f == "heading_gap_mdeg") o.heading.gap_rad = 1e-3 * d * kDegToRad;
    if (f == "heading_sd_mdeg") o.heading.sd_rad = 1e-3 * d * kDegToRad;
    if (f == "heading_gate_csd") o.heading.gate_sigma = 1e-2 * d;
  }
  o.heading.turns =
      std::isfinite(o.heading.turn_rad) ? static_cast<int>(std::lround(o.heading.turn_rad / (2.0 * kPi))) : 0;
  if (!o.end.valid) o.end.gap_m = kNaN;
  return o;
}

HeadingDecision decideHeading(const ClosedPathConfig& c, double start_yaw_rad, double end_yaw_rad, double end_yaw_var) {
  HeadingDecision h;
  h.turn_rad = end_yaw_rad - start_yaw_rad;
  h.turns = static_cast<int>(std::lround(h.turn_rad / (2.0 * kPi)));
  h.gap_rad = h.turn_rad - 2.0 * kPi * h.turns;
  const double hs = c.heading_sd_deg * kDegToRad;
  h.gate_sigma = c.heading_gate_sigma;
  h.sd_rad = std::sqrt(std::max(0.0, end_yaw_var) + hs * hs);
  if (c.heading == "same") {
    h.same = true, h.reason = HeadingClosure::kSame;
  } else if (c.heading == "free") {
    h.same = false, h.reason = HeadingClosure::kFree;
  } else {
    h.same = std::abs(h.gap_rad) <= c.heading_gate_sigma * h.sd_rad;
    h.reason = h.same ? HeadingClosure::kDetected : HeadingClosure::kNotDetected;
  }
  return h;
}

std::string describeHeading(const HeadingDecision& h) {
  const auto deg = [](double rad, int d) { return fixed(rad / kDegToRad, d); };
  const std::string turned = "net turn " + deg(h.turn_rad, 1) + " deg, " + deg(std::abs(h.gap_rad), 1) + " deg from " +
                             std::to_string(h.turns) + " whole turn(s)";
  const std::string gate = fixed(h.gate_sigma, 1) + " s.d. (" + deg(h.gate_sigma * h.sd_rad, 1) +
                           " deg: the method's heading s.d. at the end with heading_sd_deg)";
  switch (h.reason) {
    case HeadingClosure::kSame: return "heading constrained: estimator.closed_path.heading is same (" + turned + ")";
    case HeadingClosure::kFree: return "position only: estimator.closed_path.heading is free (" + turned + ")";
    case HeadingClosure::kDetected: return "heading constrained: " + turned + ", within " + gate;
    case HeadingClosure::kNotDetected:
      return "position only: " + turned + ", more than " + gate + ", so the end heading is not known";
  }
  return "?";
}

EndConstraint endConstraint(const ClosedPathConfig& c, const CartPose& start, double end_yaw_rad, double end_yaw_var) {
  EndConstraint e;
  e.heading = decideHeading(c, start.yaw_rad, end_yaw_rad, end_yaw_var);
  e.target = Eigen::Vector3d(start.x_m, start.y_m, start.yaw_rad + 2.0 * kPi * e.heading.turns);
  const double p2 = c.position_sd_m * c.position_sd_m;
  const double h = c.heading_sd_deg * kDegToRad;
  // A free heading's row measures nothing (zero row of H, no innovation): unit noise keeps S invertible.
  e.R = Eigen::Vector3d(p2, p2, e.heading.same ? h * h : 1.0).asDiagonal();
  return e;
}

GyroTrackModel gyroTrackModel(const GyroCalibration& g, const OdometryUncertainty& u, double still_start_s) {
  GyroTrackModel m;
  m.scale_factor = g.scale_factor;
  m.arw_rad_per_sqrt_s = g.arw_rad_per_sqrt_s;
  m.rrw_radps_per_sqrt_s = g.rate_random_walk_radps_per_sqrt_s;
  const double T = still_start_s;
  // The gyro method's bias is the mean raw rate over the standstill: white noise averaged over T (ARW / sqrt(T)),
  // and the bias's random walk between the standstill's mean instant and the start of motion (RRW^2 T / 3).
  m.bias_sd_radps = T > 0.0 ? std::sqrt(m.arw_rad_per_sqrt_s * m.arw_rad_per_sqrt_s / T +
                                        m.rrw_radps_per_sqrt_s * m.rrw_radps_per_sqrt_s * T / 3.0)
                            : g.turn_on_bias_sd_radps;
  m.gyro_scale_sd = u.gyro_scale_sd;
  m.wheel_scale_sd = u.distance_scale_sd;
  m.roll_noise_m_per_sqrt_m = u.roll_noise_m_per_sqrt_m;
  return m;
}

namespace {
/// The index of the first step (pose k from k-1) in which the track moves; track.size() if it never does.
size_t firstMove(const std::vector<CartPose>& track) {
  for (size_t k = 1; k < track.size(); ++k) {
    if (track[k].distance_m != track[k - 1].distance_m || track[k].yaw_rad != track[k - 1].yaw_rad) return k;
  }
  return track.size();
}
}  // namespace

double stillAtStartS(const std::vector<CartPose>& track) {
  const size_t k = firstMove(track);
  if (track.empty() || k == 0) return 0.0;
  return 1e-6 * static_cast<double>(track[k - 1].time_us - track.front().time_us);
}

GyroTrackStep gyroTrackStep(const CartPose& a, const CartPose& b, const GyroTrackModel& m) {
  GyroTrackStep st;
  GyroTrackMat& F = st.F;
  const double sf = m.scale_factor;
  const double ds = b.distance_m - a.distance_m;
  const double dyaw = b.yaw_rad - a.yaw_rad;
  const double T = std::max(0.0, 1e-6 * static_cast<double>(b.time_us - a.time_us));
  const double mid = a.yaw_rad + 0.5 * dyaw;
  const double cs = std::cos(mid), sn = std::sin(mid);
  // Heading change error: dyaw * gyro scale error - scale * T * bias error (+ ARW).
  const double dd_db = -sf * T, dd_dg = dyaw;
  F(kGyaw, kGbias) = dd_db;
  F(kGyaw, kGgyroScale) = dd_dg;
  // Position: along the mean heading, whose error is the heading error plus half the step's.
  F(kGx, kGyaw) = -ds * sn;
  F(kGy, kGyaw) = ds * cs;
  F(kGx, kGbias) = -0.5 * ds * sn * dd_db;
  F(kGy, kGbias) = 0.5 * ds * cs * dd_db;
  F(kGx, kGgyroScale) = -0.5 * ds * sn * dd_dg;
  F(kGy, kGgyroScale) = 0.5 * ds * cs * dd_dg;
  F(kGx, kGwheelScale) = cs * ds;
  F(kGy, kGwheelScale) = sn * ds;
  // Noise: ARW on the heading change, both wheels' rolling on the distance, the bias's random walk.
  Eigen::Matrix<double, kGyroTrackStates, 2> G = Eigen::Matrix<double, kGyroTrackStates, 2>::Zero();
  G(kGx, kStepNoiseDs) = cs;
  G(kGy, kStepNoiseDs) = sn;
  G(kGx, kStepNoiseDyaw) = -0.5 * ds * sn;
  G(kGy, kStepNoiseDyaw) = 0.5 * ds * cs;
  G(kGyaw, kStepNoiseDyaw) = 1.0;
  const double var_ds = 0.5 * m.roll_noise_m_per_sqrt_m * m.roll_noise_m_per_sqrt_m * std::abs(ds);
  const double var_yaw = sf * sf * m.arw_rad_per_sqrt_s * m.arw_rad_per_sqrt_s * T;
  st.Q = G * Eigen::Vector2d(var_ds, var_yaw).asDiagonal() * G.transpose();
  st.Q(kGbias, kGbias) += m.rrw_radps_per_sqrt_s * m.rrw_radps_per_sqrt_s * T;
  return st;
}

GyroTrackVec gyroTrackErrorStep(const CartPose& a, const CartPose& b, const GyroTrackModel& m,
                                const GyroTrackVec& e_a) {
  const double ds = b.distance_m - a.distance_m;
  const double dyaw = b.yaw_rad - a.yaw_rad;
  const double T = std::max(0.0, 1e-6 * static_cast<double>(b.time_us - a.time_us));
  const double true_dyaw = (1.0 + e_a(kGgyroScale)) * (dyaw - m.scale_factor * T * e_a(kGbias));
  const double true_ds = (1.0 + e_a(kGwheelScale)) * ds;
  const double true_mid = a.yaw_rad + e_a(kGyaw) + 0.5 * true_dyaw, mid = a.yaw_rad + 0.5 * dyaw;
  GyroTrackVec e_b = e_a;  // the bias and scale errors carry over
  e_b(kGx) += true_ds * std::cos(true_mid) - ds * std::cos(mid);
  e_b(kGy) += true_ds * std::sin(true_mid) - ds * std::sin(mid);
  e_b(kGyaw) += true_dyaw - dyaw;
  return e_b;
}

namespace {
/// The error model's steps along a gyro track: the transition F and process noise Q from pose k-1 to pose k (Eq. 5's
/// step linearised about the track; the error is truth minus track), and the prior at the start.
class GyroErrorSteps {
 public:
  GyroErrorSteps(const std::vector<CartPose>& track, const GyroTrackModel& m)
      : track_(track), m_(m), move_(firstMove(track)) {}
  GyroTrackMat prior() const {
    GyroTrackMat P0 = GyroTrackMat::Zero();
    P0(kGbias, kGbias) = m_.bias_sd_radps * m_.bias_sd_radps;
    P0(kGgyroScale, kGgyroScale) = m_.gyro_scale_sd * m_.gyro_scale_sd;
    P0(kGwheelScale, kGwheelScale) = m_.wheel_scale_sd * m_.wheel_scale_sd;
    return P0;
  }
  /// Still at the start the heading is held at 0: nothing accumulates (F = I, Q = 0).
  GyroTrackStep transition(size_t k) const {
    return k < move_ ? GyroTrackStep{} : gyroTrackStep(track_[k - 1], track_[k], m_);
  }
  /// The error covariance at the end (the forward pass).
  GyroTrackMat endCovariance() const {
    GyroTrackMat P = prior();
    for (size_t k = 1; k < track_.size(); ++k) {
      const GyroTrackStep st = transition(k);
      P = st.F * P * st.F.transpose() + st.Q;
    }
    return P;
  }

 private:
  const std::vector<CartPose>& track_;
  GyroTrackModel m_;
  size_t move_;
};

/// The end constraint on the track's end error, z = target - track end = H error + noise (a free heading's row
/// measures nothing): H, S^-1 and S^-1 z, given the end's error covariance P.
struct EndUpdate {
  Eigen::Matrix<double, 3, kGyroTrackStates> H;
  Eigen::Matrix3d S_inv;
  Eigen::Vector3d w;
};
EndUpdate endUpdate(const CartPose& end, const GyroTrackMat& P, const EndConstraint& c) {
  EndUpdate u;
  u.H = endConstraintRows<kGyroTrackStates>(c, kGx, kGy, kGyaw);
  Eigen::Vector3d nu = c.target - Eigen::Vector3d(end.x_m, end.y_m, end.yaw_rad);
  if (!c.heading.same) nu(kEndYaw) = 0.0;
  const Eigen::Matrix3d S = u.H * P * u.H.transpose() + c.R;
  u.S_inv = S.inverse();
  u.w = u.S_inv * nu;
  return u;
}

/// Pose p moved by its error's smoothed mean d, with the smoothed (x, y, yaw) covariance Ps.
CartPose correctedPose(CartPose p, const GyroTrackVec& d, const GyroTrackMat& Ps, Method as) {
  p.method = as;
  p.x_m += d(kGx);
  p.y_m += d(kGy);
  p.yaw_rad += d(kGyaw);
  p.distance_m *= 1.0 + d(kGwheelScale);
  p.forward_speed_mps *= 1.0 + d(kGwheelScale);
  constexpr int kPose[3] = {kGx, kGy, kGyaw};
  for (size_t r = 0; r < 3; ++r) {
    for (size_t q = 0; q < 3; ++q) p.covariance[3 * r + q] = Ps(kPose[r], kPose[q]);
  }
  return p;
}
}  // namespace

Eigen::Matrix3d gyroTrackEndCovariance(const std::vector<CartPose>& track, const GyroTrackModel& model) {
  const GyroTrackMat P = GyroErrorSteps(track, model).endCovariance();
  Eigen::Matrix3d pose;
  constexpr int kPose[3] = {kGx, kGy, kGyaw};
  for (int r = 0; r < 3; ++r) {
    for (int q = 0; q < 3; ++q) pose(r, q) = P(kPose[r], kPose[q]);
  }
  return pose;
}

std::vector<CartPose> closeGyroTrack(const std::vector<CartPose>& track, const GyroTrackModel& m,
                                     const EndConstraint& c, Method as) {
  using Mat63 = Eigen::Matrix<double, kGyroTrackStates, 3>;
  std::vector<CartPose> out;
  if (track.size() < 2 || !track.back().valid) return out;
  const size_t n = track.size();
  const GyroErrorSteps steps(track, m);
  // Forward: the error covariance at the end, and the constraint on it.
  const EndUpdate end = endUpdate(track.back(), steps.endCovariance(), c);
  // Backward: M_k = Phi(end, k)^T H^T, so that cov(error_k, z) = P_k M_k.
  std::vector<Mat63> M(n);
  M[n - 1] = end.H.transpose();
  for (size_t k = n - 1; k > 0; --k) M[k - 1] = steps.transition(k).F.transpose() * M[k];
  // Forward again: every pose moved by its error's cross-covariance with the end, x_k|N = P_k M_k S^-1 nu.
  out.reserve(n);
  GyroTrackMat P = steps.prior();
  for (size_t k = 0; k < n; ++k) {
    if (k > 0) {
      const GyroTrackStep st = steps.transition(k);
      P = st.F * P * st.F.transpose() + st.Q;
    }
    const Mat63 C = P * M[k];
    const GyroTrackVec d = C * end.w;
    GyroTrackMat Ps = P - C * end.S_inv * C.transpose();
    Ps = 0.5 * (Ps + Ps.transpose());
    out.push_back(correctedPose(track[k], d, Ps, as));
  }
  return out;
}

}  // namespace mocart
