#include "mocart/core/fused.hpp"
#include "mocart/core/fused_models.hpp"

#include "mocart/core/loop_closure.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/core/safe_math.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace mocart {

namespace {
constexpr double kZuptBatchS = 0.2;         // still time summed into one zero-velocity update, s
constexpr double kHeadingWindowM = 1.0;     // wheel travel summed into one encoder-heading update, m
constexpr double kFootWindowS = 1.0;        // time over which foot speeds are averaged into one update, s
constexpr int kFootMinFrames = 20;          // foot measurements needed in a window
constexpr double kFootMinTravelM = 0.2;     // the cart must roll this far in the window (a still cart: ZUPT's job)
constexpr double kGateSigma = 3.0;          // foot-speed innovations beyond this many s.d. are rejected
constexpr double kValidBiasFraction = 0.5;  // the heading is trusted once the bias s.d. is below this x turn-on s.d.
constexpr int kKnotEvery = 25;              // a full smoother step at least this often (in encoder steps)
constexpr double kFixMaxLateS = 0.05;       // a fiducial frame this much older than the step before it: not applied
constexpr int kRecoverRounds = 5;           // rounds in a row of a consistent cluster the estimate rejects: it is lost
constexpr double kRecoverMinRangeM = 1.0;   // lost: the heading variance grows by the innovation over the range

/// The squared 2-D Mahalanobis distance with the same tail probability as |z| > sigma in 1-D (chi-square, 2 degrees
/// of freedom: P(d^2 > t) = exp(-t / 2)); 11.83 for 3 sigma.
double gate2d(double sigma) {
  const double p = std::erfc(sigma / std::sqrt(2.0));
  return p > 0.0 ? -2.0 * std::log(p) : sigma * sigma;
}
/// The (x, y, yaw) block of a state covariance, row-major as CartPose::covariance holds it.
template <class Mat>
void copyPoseCovariance(const Mat& P, std::array<double, 9>& cov) {
  constexpr int kPose[3] = {kFx, kFy, kFyaw};
  for (size_t r = 0; r < 3; ++r) {
    for (size_t c = 0; c < 3; ++c) cov[3 * r + c] = P(kPose[r], kPose[c]);
  }
}
/// One step of a smoothed track (smoothed(), closedSmoothed()): the step's history entry l with its smoothed state xs
/// and the covariance P of its knot. The distance is rescaled by the smoothed wheel scale.
template <class Light, class Vec, class Mat>
CartPose smoothedPose(const Light& l, const Vec& xs, const Mat& P, Method method, bool valid) {
  CartPose p;
  p.time_us = l.time_us;
  p.method = method;
  p.x_m = xs(kFx);
  p.y_m = xs(kFy);
  p.yaw_rad = xs(kFyaw);
  copyPoseCovariance(P, p.covariance);
  p.forward_speed_mps = l.speed_mps;
  p.yaw_rate_radps = l.yaw_rate_radps;
  p.distance_m = l.distance_m * (1.0 + xs(kFwheelScale)) / (1.0 + l.x(kFwheelScale));
  p.valid = valid;
  return p;
}

/// Where a step at t lies between the steps of two knots at t0 and t1: 0 at the first, 1 at the second (0 if they are
/// at one instant). Between two knots there are only predictions, so the correction is interpolated in time by it.
double betweenKnots(int64_t t, int64_t t0_us, int64_t t1_us) {
  const double t0 = static_cast<double>(t0_us);
  const double t1 = static_cast<double>(t1_us);
  return t1 > t0 ? (static_cast<double>(t) - t0) / (t1 - t0) : 0.0;
}
}  // namespace

FusedFilter::FusedFilter(WheelGeometry wheels, GyroCalibration gyro, OdometryUncertainty uncertainty, FusedConfig cfg,
                         FootConfig foot, bool keep_history)
    : wheels_(wheels),
      gyro_(gyro),
      uncertainty_(uncertainty),
      cfg_(cfg),
      foot_(std::move(foot)),
      keep_history_(keep_history) {
  P_(kFbias, kFbias) = gyro_.turn_on_bias_sd_radps * gyro_.turn_on_bias_sd_radps;
  P_(kFgyroScale, kFgyroScale) = uncertainty_.gyro_scale_sd * uncertainty_.gyro_scale_sd;
  P_(kFwheelScale, kFwheelScale) = uncertainty_.distance_scale_sd * uncertainty_.distance_scale_sd;
  const double drift_sd = uncertainty_.diameter_ratio_sd / wheels_.separation_m;
  P_(kFencDrift, kFencDrift) = drift_sd * drift_sd;
  x_(kFfootBias) = cfg_.foot_speed_bias;
  P_(kFfootBias, kFfootBias) = cfg_.foot_speed_bias_sd * cfg_.foot_speed_bias_sd;
  P_(kFencScale, kFencScale) = uncertainty_.separation_sd * uncertainty_.separation_sd;
}

bool FusedFilter::addGyro(const GyroSample& s) {
  if (!s.valid || !std::isfinite(s.yaw_rate_radps) || !(s.dt_s > 0.0) || s.dt_s > 1.0) return false;
  const double angle = std::isfinite(s.delta_angle_rad) ? s.delta_angle_rad : s.yaw_rate_radps * s.dt_s;
  if (!prev_) return true;  // before the first encoder sample: nothing to integrate into
  have_gyro_ = true;
  last_rate_radps_ = s.yaw_rate_radps;
  gyro_angle_rad_ += angle;
  gyro_dt_s_ += s.dt_s;
  return true;
}

void FusedFilter::addMocap(const MocapFrame& f) {
  const FootStep s = foot_.update(f);
  if (s.measured && std::isfinite(s.raw_speed_mps)) {
    foot_sum_mps_ += s.raw_speed_mps;
    ++foot_n_;
  }
  if (!fixes_on_) return;
  const int64_t interval_us = std::llround(fid_.min_interval_s * 1e6);
  if (fid_last_round_us_ && satSub(f.time_us, *fid_last_round_us_) < interval_us) return;
  // Labels to survey indices: again only when the frame's layout changed (one stream keeps its labels).
  bool same = f.markers.size() == fid_frame_labels_.size();
  for (size_t i = 0; same && i < f.markers.size(); ++i) same = f.markers[i].label == fid_frame_labels_[i];
  if (!same) {
    fid_frame_labels_.resize(f.markers.size());
    fid_frame_index_.assign(f.markers.size(), -1);
    for (size_t i = 0; i < f.markers.size(); ++i) {
      fid_frame_labels_[i] = f.markers[i].label;
      const auto it = fid_index_.find(f.markers[i].label);
      if (it != fid_index_.end()) fid_frame_index_[i] = it->second;
    }
  }
  std::vector<FiducialObs> obs;
  for (size_t i = 0; i < f.markers.size(); ++i) {
    const Marker& m = f.markers[i];
    if (fid_frame_index_[i] < 0 || !m.visible || !m.p_m.allFinite()) continue;
    obs.push_back(FiducialObs{fid_frame_index_[i], m.p_m.head<2>()});
  }
  if (obs.empty()) return;
  counters_.fiducial_late += static_cast<int64_t>(fid_pending_.size());  // a round never applied (no step since)
  fid_pending_ = std::move(obs);
  fid_pending_us_ = f.time_us;
  fid_last_round_us_ = f.time_us;
}

void FusedFilter::setFiducials(const FiducialConfig& f) {
  fid_ = f;
  fixes_on_ = f.use_fixes && !f.markers.empty();
  fid_index_.clear();
  for (size_t i = 0; i < f.markers.size(); ++i) fid_index_[f.markers[i].label] = static_cast<int32_t>(i);
  fid_frame_labels_.clear();
  fid_frame_index_.clear();
  fid_pending_.clear();
  fid_last_round_us_.reset();
}

/// One fiducial round's markers: each one's innovation (seen - predicted, cart frame x, y) and Jacobian, and the
/// noise of their positions: the survey (each marker its own) and the cameras' shake (the same on every marker of a
/// frame).
struct FusedFilter::FixRound {
  std::vector<Eigen::Vector2d> nu;
  std::vector<FusedRows2> H;
  double own2 = 0.0, shake2 = 0.0;

  size_t size() const { return nu.size(); }
  void erase(size_t i) {
    nu.erase(nu.begin() + static_cast<std::ptrdiff_t>(i));
    H.erase(H.begin() + static_cast<std::ptrdiff_t>(i));
  }
  /// The round as one measurement: stacked Jacobians and innovations, and the noise with the shared shake.
  void stack(Eigen::MatrixXd& Hs, Eigen::VectorXd& ns, Eigen::MatrixXd& R) const {
    const Eigen::Index n = static_cast<Eigen::Index>(nu.size());
    Hs.resize(2 * n, kFusedStates), ns.resize(2 * n), R.resize(2 * n, 2 * n);
    for (Eigen::Index i = 0; i < n; ++i) {
      Hs.block(2 * i, 0, 2, kFusedStates) = H[static_cast<size_t>(i)];
      ns.segment(2 * i, 2) = nu[static_cast<size_t>(i)];
      for (Eigen::Index j = 0; j < n; ++j) {
        R.block(2 * i, 2 * j, 2, 2) = (shake2 + (i == j ? own2 : 0.0)) * Eigen::Matrix2d::Identity();
      }
    }
  }
  /// Marker i alone against the estimate: its squared Mahalanobis distance.
  double alone(size_t i, const Mat& P) const {
    const Eigen::Matrix2d Si = H[i] * P * H[i].transpose() + (own2 + shake2) * Eigen::Matrix2d::Identity();
    return nu[i].dot(Si.ldlt().solve(nu[i]));
  }
  /// Against the others (three or more): the marker whose innovation the rest predict worst, and its distance.
  std::pair<double, Eigen::Index> worstAgainstOthers(const Mat& P) const {
    Eigen::MatrixXd Hs, R;
    Eigen::VectorXd ns;
    stack(Hs, ns, R);
    const Eigen::MatrixXd S = Hs * P * Hs.transpose() + R;
    const Eigen::Index n = static_cast<Eigen::Index>(nu.size());
    double worst = -1.0;
    Eigen::Index worst_i = -1;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double d2 = givenOthers(S, ns, i);
      if (d2 > worst) worst = d2, worst_i = i;
    }
    return std::make_pair(worst, worst_i);
  }
  /// Marker i's squared distance from its conditional given the others' innovations (S, ns: the stacked round).
  static double givenOthers(const Eigen::MatrixXd& S, const Eigen::VectorXd& ns, Eigen::Index i) {
    const Eigen::Index n = ns.size() / 2;
    // The others' rows and columns (all but 2i, 2i+1).
    Eigen::MatrixXd Soo(2 * (n - 1), 2 * (n - 1)), Sio(2, 2 * (n - 1));
    Eigen::VectorXd no(2 * (n - 1));
    for (Eigen::Index a = 0, ra = 0; a < n; ++a) {
      if (a == i) continue;
      no.segment(2 * ra, 2) = ns.segment(2 * a, 2);
      Sio.block(0, 2 * ra, 2, 2) = S.block(2 * i, 2 * a, 2, 2);
      for (Eigen::Index b = 0, rb = 0; b < n; ++b) {
        if (b == i) continue;
        Soo.block(2 * ra, 2 * rb, 2, 2) = S.block(2 * a, 2 * b, 2, 2);
        ++rb;
      }
      ++ra;
    }
    const auto ldlt = Soo.ldlt();
    const Eigen::Vector2d r = ns.segment(2 * i, 2) - Sio * ldlt.solve(no);
    const Eigen::Matrix2d C = S.block(2 * i, 2 * i, 2, 2) - Sio * ldlt.solve(Sio.transpose());
    return r.dot(C.ldlt().solve(r));
  }
};

bool FusedFilter::applyFixes(int64_t t_us, double ds, double dyaw, double dt) {
  std::vector<FiducialObs> obs;
  obs.swap(fid_pending_);
  // The frame was taken back_s before this step's end: the pose then is this one less that part of the step's
  // motion (constant speed and turn rate over the step).
  const double back_s = usToSeconds(satSub(t_us, fid_pending_us_));
  if (!(back_s <= dt + kFixMaxLateS) || back_s < -kFixMaxLateS) {
    counters_.fiducial_late += static_cast<int64_t>(obs.size());
    return false;
  }
  const double v = dt > 0.0 ? ds / dt : 0.0, w = dt > 0.0 ? dyaw / dt : 0.0;
  FixRound round = predictFixes(obs, fiducialFrame(x_, v, w, back_s));
  if (!gateFixes(round)) return false;
  applyJointFix(round);
  return true;
}

FusedFilter::FixRound FusedFilter::predictFixes(const std::vector<FiducialObs>& obs, const FiducialFrame& frame) {
  FixRound round;
  round.own2 = fid_.position_sd_m * fid_.position_sd_m, round.shake2 = fid_.shake_sd_m * fid_.shake_sd_m;
  // A marker predicted where the cameras cannot see it is not used.
  const MocapView& vw = fid_.view;
  const double mg = fid_.view_margin_m;
  for (const FiducialObs& o : obs) {
    const Eigen::Vector3d& sw = fid_.markers[static_cast<size_t>(o.index)].world_m;
    const FiducialFit m = fiducialMeasurement(frame, sw.head<2>());
    const Eigen::Vector2d& pred = m.predicted;
    if (!(pred.x() >= vw.min_x_m - mg && pred.x() <= vw.max_x_m + mg && std::abs(pred.y()) <= vw.half_width_m + mg &&
          sw.z() <= vw.max_z_m + mg)) {
      ++counters_.fiducial_unseeable;
      continue;
    }
    round.nu.push_back(o.z - pred);
    round.H.push_back(m.H);
  }
  return round;
}

bool FusedFilter::gateFixes(FixRound& round) {
  const double gate = gate2d(fid_.gate_sigma);
  // Lost: three or more markers that agree with each other and all disagree with the estimate. For a moment that is
  // a moved cluster (outliers); for kRecoverRounds rounds in a row it is the estimate: its pose covariance is widened
  // to the innovations' size and the round is used.
  bool all_fail = round.size() >= 3;
  for (size_t i = 0; all_fail && i < round.size(); ++i) all_fail = round.alone(i, P_) > gate;
  if (all_fail && round.worstAgainstOthers(P_).first <= gate) {
    if (++fid_lost_rounds_ < kRecoverRounds) {
      counters_.fiducial_outliers += static_cast<int64_t>(round.size());
      return false;
    }
    widenPoseToFixes(round);
  } else {
    for (size_t i = 0; i < round.size();) {
      if (round.alone(i, P_) > gate) {
        ++counters_.fiducial_outliers;
        round.erase(i);
      } else {
        ++i;
      }
    }
  }
  // Against the others, one at a time.
  while (round.size() >= 3) {
    const auto [worst, worst_i] = round.worstAgainstOthers(P_);
    if (!(worst > gate)) break;
    ++counters_.fiducial_outliers;
    round.erase(static_cast<size_t>(worst_i));
  }
  return round.size() > 0;
}

void FusedFilter::widenPoseToFixes(const FixRound& round) {
  // The heading's share: the largest innovation over the markers' mean range (the heading column of H), 1 m at
  // least.
  double e2 = 0.0, range = 0.0;
  for (size_t i = 0; i < round.size(); ++i) {
    e2 = std::max(e2, round.nu[i].squaredNorm());
    range += round.H[i].col(kFyaw).norm() / static_cast<double>(round.size());
  }
  range = std::max(range, kRecoverMinRangeM);
  P_(kFx, kFx) += e2;
  P_(kFy, kFy) += e2;
  P_(kFyaw, kFyaw) += e2 / (range * range);
  ++counters_.fiducial_recoveries;
}

void FusedFilter::applyJointFix(const FixRound& round) {
  // One joint update with the shared shake.
  Eigen::MatrixXd Hs, R;
  Eigen::VectorXd ns;
  round.stack(Hs, ns, R);
  const Eigen::MatrixXd S = Hs * P_ * Hs.transpose() + R;
  const Eigen::MatrixXd K = P_ * Hs.transpose() * S.ldlt().solve(Eigen::MatrixXd::Identity(S.rows(), S.cols()));
  x_ += K * ns;
  const Mat I_KH = Mat::Identity() - K * Hs;
  P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();
  counters_.fiducial_fixes += static_cast<int64_t>(round.size());
  fid_lost_rounds_ = 0;
}

void FusedFilter::measure(const Eigen::Matrix<double, 1, kFusedStates>& H, double innovation, double R) {
  const double S = (H * P_ * H.transpose()).value() + R;
  if (!(S > 0.0)) return;
  const Vec K = P_ * H.transpose() / S;
  x_ += K * innovation;
  // Joseph form: stays symmetric and positive semi-definite.
  const Mat I_KH = Mat::Identity() - K * H;
  P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();
}

CartPose FusedFilter::pose(int64_t time_us, bool valid) const {
  CartPose p;
  p.time_us = time_us;
  p.method = Method::kFused;
  p.x_m = x_(kFx);
  p.y_m = x_(kFy);
  p.yaw_rad = x_(kFyaw);
  copyPoseCovariance(P_, p.covariance);
  p.distance_m = distance_m_;
  p.valid = valid;
  return p;
}

CartPose FusedFilter::update(const EncoderSample& e, bool rebase) {
  if (!prev_) return firstStep(e);
  const StepInputs s = beginStep(e, rebase);
  const BodyIncrement step = predict(s);
  bool measured = false;
  if (zuptUpdate(s)) measured = true;
  if (headingUpdate(s)) measured = true;
  if (footSpeedUpdate(s)) measured = true;
  // Fiducials seen since the previous step: absolute fixes of the pose.
  fixed_this_step_ = !fid_pending_.empty() && applyFixes(e.time_us, step.ds_m, step.dyaw_rad, s.dt);
  if (fixed_this_step_) measured = true;
  return stepPose(e.time_us, s, step, measured);
}

CartPose FusedFilter::firstStep(const EncoderSample& e) {
  prev_ = e;
  gyro_angle_rad_ = gyro_dt_s_ = 0.0;
  counters_.fiducial_late += static_cast<int64_t>(fid_pending_.size());  // no pose to fix yet
  fid_pending_.clear();
  CartPose p = pose(e.time_us, false);
  record(e.time_us, true, p);
  return p;
}

FusedFilter::StepInputs FusedFilter::beginStep(const EncoderSample& e, bool rebase) {
  StepInputs s;
  s.rebase = rebase;
  const int64_t dl = rebase ? 0 : satSub(e.left_count, prev_->left_count);
  const int64_t dr = rebase ? 0 : satSub(e.right_count, prev_->right_count);
  s.dt = usToSeconds(satSub(e.time_us, prev_->time_us));
  prev_ = e;
  s.wheels = wheelTravel(dl, dr, wheels_);
  s.enc = bodyIncrement(s.wheels, wheels_.separation_m);
  s.gyro_angle_rad = gyro_angle_rad_, s.gyro_dt_s = gyro_dt_s_;
  gyro_angle_rad_ = gyro_dt_s_ = 0.0;
  s.across_gap = across_gap_ && !rebase;  // the first step after a resume
  across_gap_ = false;
  if (s.across_gap) bias_known_ = false;  // decided again at the step's end from the inflated bias variance
  s.still = dl == 0 && dr == 0 && !rebase;
  if (s.still) {
    still_s_ += s.dt;
  } else {
    zupt_angle_rad_ = zupt_dt_s_ = 0.0;  // the leftover of a stop (under one batch) is dropped
    still_s_ = 0.0;
    stop_counted_ = false;
  }
  s.zupt = s.still && still_s_ >= cfg_.zupt_still_s && s.gyro_dt_s > 0.0;
  return s;
}

double FusedFilter::rollHeadingVar(double abs_travel_m) const {
  const double b = wheels_.separation_m;
  return uncertainty_.roll_noise_m_per_sqrt_m * uncertainty_.roll_noise_m_per_sqrt_m * abs_travel_m / (b * b);
}

BodyIncrement FusedFilter::predict(const StepInputs& s) {
  const double sf = gyro_.scale_factor;
  const double arw = gyro_.arw_rad_per_sqrt_s, rrw = gyro_.rate_random_walk_radps_per_sqrt_s;
  const double dt = s.dt, T = s.gyro_dt_s;
  Mat Q = Mat::Zero();
  Q(kFbias, kFbias) = rrw * rrw * std::max(dt, T);
  FusedTransition t = fusedStillStep(x_);
  if (!s.zupt) {
    double var_yaw = 0.0;
    if (s.across_gap) {
      // Across the gap the gyro saw only the last part: the heading change is the encoders' (scrubbing and rolling
      // noise), plus the gyro's random walks over the gap; the bias variance grows by its random walk (Q above).
      t = fusedEncoderStep(x_, s.enc);
      var_yaw = rollHeadingVar(std::abs(s.wheels.left_m) + std::abs(s.wheels.right_m)) +
                std::pow(cfg_.scrub_fraction * s.enc.dyaw_rad, 2) + sf * sf * arw * arw * dt +
                sf * sf * rrw * rrw * dt * dt * dt / 3.0;
    } else {
      t = fusedGyroStep(x_, s.gyro_angle_rad, T, sf, s.enc.ds_m);
      var_yaw = sf * sf * arw * arw * T;  // the gyro's angle random walk
    }
    // Each wheel's rolling noise on the distance.
    const double roll2 = uncertainty_.roll_noise_m_per_sqrt_m * uncertainty_.roll_noise_m_per_sqrt_m;
    const double var_ds = 0.25 * roll2 * (std::abs(s.wheels.left_m) + std::abs(s.wheels.right_m));
    Q += t.G * Eigen::Vector2d(var_ds, var_yaw).asDiagonal() * t.G.transpose();
  }
  x_ = t.x;
  P_ = t.F * P_ * t.F.transpose() + Q;
  distance_m_ += t.ds_m;
  if (keep_history_) {
    F_acc_ = t.F * F_acc_;
    x_prior_ = x_;
    P_prior_ = P_;
  }
  return BodyIncrement{t.ds_m, t.dyaw_rad};
}

bool FusedFilter::zuptUpdate(const StepInputs& s) {
  if (!s.zupt) return false;
  // Still: the gyro reads its bias alone (raw units), with its angle random walk; batched over kZuptBatchS.
  zupt_angle_rad_ += s.gyro_angle_rad;
  zupt_dt_s_ += s.gyro_dt_s;
  if (!(zupt_dt_s_ >= kZuptBatchS)) return false;
  if (!stop_counted_) ++counters_.stops;  // the first update of this stop
  stop_counted_ = true;
  const FusedScalarFit m = zuptMeasurement(x_, zupt_angle_rad_, zupt_dt_s_);
  const double arw = gyro_.arw_rad_per_sqrt_s;
  measure(m.H, m.innovation, arw * arw * zupt_dt_s_);
  zupt_angle_rad_ = zupt_dt_s_ = 0.0;
  ++counters_.zupt_updates;
  bias_known_ = true;
  return true;
}

bool FusedFilter::headingUpdate(const StepInputs& s) {
  if (s.still || s.rebase || s.across_gap) {
    win_enc_yaw_rad_ = win_gyro_rad_ = win_gyro_dt_s_ = win_abs_travel_m_ = win_dist_m_ = 0.0;
    return false;
  }
  win_enc_yaw_rad_ += s.enc.dyaw_rad;
  win_gyro_rad_ += s.gyro_angle_rad;
  win_gyro_dt_s_ += s.gyro_dt_s;
  win_abs_travel_m_ += std::abs(s.wheels.left_m) + std::abs(s.wheels.right_m);
  win_dist_m_ += s.enc.ds_m;
  if (!(std::abs(win_dist_m_) >= kHeadingWindowM && win_gyro_dt_s_ > 0.0)) return false;
  // Noise: the rolling over the separation, the scrubbing fraction of the turn and the gyro's angle random walk.
  const double sf = gyro_.scale_factor, arw = gyro_.arw_rad_per_sqrt_s;
  const HeadingWindow w{win_enc_yaw_rad_, win_gyro_rad_, win_gyro_dt_s_, win_dist_m_};
  const FusedScalarFit m = encoderHeadingMeasurement(x_, w, sf);
  const double R = rollHeadingVar(win_abs_travel_m_) + std::pow(cfg_.scrub_fraction * win_enc_yaw_rad_, 2) +
                   sf * sf * arw * arw * win_gyro_dt_s_;
  measure(m.H, m.innovation, R);
  ++counters_.heading_updates;
  win_enc_yaw_rad_ = win_gyro_rad_ = win_gyro_dt_s_ = win_abs_travel_m_ = win_dist_m_ = 0.0;
  return true;
}

bool FusedFilter::footSpeedUpdate(const StepInputs& s) {
  if (s.across_gap) {
    foot_sum_mps_ = foot_dt_s_ = foot_enc_m_ = 0.0;  // the window does not span the gap
    foot_n_ = 0;
  } else {
    foot_enc_m_ += s.enc.ds_m;
    foot_dt_s_ += s.dt;
  }
  if (!(foot_dt_s_ >= kFootWindowS)) return false;
  bool measured = false;
  if (foot_n_ >= kFootMinFrames && foot_enc_m_ >= kFootMinTravelM) {
    // The mean foot-referenced speed over the window against the encoder speed, gated.
    const FusedScalarFit m = footSpeedMeasurement(x_, foot_sum_mps_ / foot_n_, foot_enc_m_ / foot_dt_s_);
    const double R = cfg_.foot_speed_noise_mps * cfg_.foot_speed_noise_mps;
    const double S = (m.H * P_ * m.H.transpose()).value() + R;
    if (m.innovation * m.innovation <= kGateSigma * kGateSigma * S) {
      measure(m.H, m.innovation, R);
      ++counters_.foot_updates;
      measured = true;
    }
  }
  foot_sum_mps_ = foot_dt_s_ = foot_enc_m_ = 0.0;
  foot_n_ = 0;
  return measured;
}

CartPose FusedFilter::stepPose(int64_t time_us, const StepInputs& s, const BodyIncrement& step, bool measured) {
  if (std::sqrt(P_(kFbias, kFbias)) <= kValidBiasFraction * gyro_.turn_on_bias_sd_radps) bias_known_ = true;
  CartPose p = pose(time_us, bias_known_ && (have_gyro_ || s.still));
  p.forward_speed_mps = s.dt > 0 ? step.ds_m / s.dt : 0.0;
  const double sf = gyro_.scale_factor;
  p.yaw_rate_radps = s.zupt || !have_gyro_ ? 0.0 : sf * (1.0 + x_(kFgyroScale)) * (last_rate_radps_ - x_(kFbias));
  record(time_us, measured, p);
  return p;
}

void FusedFilter::record(int64_t time_us, bool measured, const CartPose& p) {
  if (!keep_history_) return;
  const bool knot = measured || rts_.empty() || ++steps_since_knot_ >= kKnotEvery;
  if (knot) {
    if (rts_.empty()) {
      rts_.push(time_us, Mat::Identity(), x_, P_, x_, P_);
    } else {
      rts_.push(time_us, F_acc_, x_prior_, P_prior_, x_, P_);
    }
    // A fix's jump (posterior - prior): the steps before this knot are on the prior's side of it.
    if (fixed_this_step_) fix_jumps_.emplace_back(static_cast<int32_t>(rts_.size()) - 1, x_ - x_prior_);
    F_acc_ = Mat::Identity();
    steps_since_knot_ = 0;
    ++counters_.smoother_knots;
  }
  light_.push_back(Light{time_us, static_cast<float>(p.forward_speed_mps), static_cast<float>(p.yaw_rate_radps),
                         p.distance_m, x_, p.valid, static_cast<int32_t>(rts_.size()) - 1});
}

size_t FusedFilter::historyBytes() const {
  // An RTS step: 3 matrices, 2 vectors and a time.
  const size_t knot = 3 * sizeof(Mat) + 2 * sizeof(Vec) + sizeof(int64_t);
  return rts_.size() * knot + light_.size() * sizeof(Light) + fix_jumps_.size() * sizeof(fix_jumps_[0]);
}

std::vector<CartPose> FusedFilter::smoothed() const {
  std::vector<CartPose> out;
  if (light_.empty()) return out;
  const auto knots = rts_.smooth();
  // Each knot's correction (smoothed - filtered), from the steps that are knots.
  std::vector<Vec> delta(knots.size(), Vec::Zero());
  std::vector<size_t> knot_step(knots.size(), 0);
  for (size_t j = 0; j < light_.size(); ++j) {
    const int32_t k = light_[j].knot;
    if (k >= 0 && (j == 0 || light_[j - 1].knot != k)) {
      knot_step[static_cast<size_t>(k)] = j;
      delta[static_cast<size_t>(k)] = knots[static_cast<size_t>(k)].x - light_[j].x;
    }
  }
  std::vector<int32_t> jump_at(knots.size(), -1);  // knot -> its index in fix_jumps_
  for (size_t i = 0; i < fix_jumps_.size(); ++i) {
    if (fix_jumps_[i].first >= 0 && static_cast<size_t>(fix_jumps_[i].first) < knots.size()) {
      jump_at[static_cast<size_t>(fix_jumps_[i].first)] = static_cast<int32_t>(i);
    }
  }
  const bool valid = bias_known_;
  out.reserve(light_.size());
  for (size_t j = 0; j < light_.size(); ++j) {
    const Light& l = light_[j];
    const size_t k = static_cast<size_t>(std::max(l.knot, 0));
    Vec d = delta[k];
    if (k + 1 < knots.size()) {
      const double a = betweenKnots(l.time_us, light_[knot_step[k]].time_us, light_[knot_step[k + 1]].time_us);
      d = (1.0 - a) * delta[k] + a * delta[k + 1];
      // Towards a fix the correction ends at the smoothed state less the prior (the filtered state jumped there).
      if (jump_at[k + 1] >= 0)
        d = (1.0 - a) * delta[k] + a * (delta[k + 1] + fix_jumps_[static_cast<size_t>(jump_at[k + 1])].second);
    }
    out.push_back(smoothedPose(l, l.x + d, knots[k].P, Method::kFusedSmoothed, valid && j > 0));
  }
  return out;
}

std::vector<CartPose> FusedFilter::closedSmoothed(const EndConstraint& c) const {
  std::vector<CartPose> out;
  if (light_.empty() || rts_.empty()) return out;
  // The constraint is one more measurement at the last step: that step becomes a knot (if it is not one) whose
  // posterior is the constrained state; the backward pass then carries it to every earlier knot.
  RtsSmoother<kFusedStates> rts = rts_;
  const size_t last = light_.size() - 1;
  const bool last_is_knot = last == 0 || light_[last - 1].knot != light_[last].knot;
  Vec x = x_;
  Mat P = P_;
  applyEndConstraint<kFusedStates>(x, P, c, kFx, kFy, kFyaw);
  if (last_is_knot) {
    rts.updateLast(x, P);
  } else {
    rts.push(light_[last].time_us, F_acc_, x_prior_, P_prior_, x, P);
  }
  const auto knots = rts.smooth();
  const auto knotOf = [&](size_t j) {
    return j == last && !last_is_knot ? knots.size() - 1 : static_cast<size_t>(std::max(light_[j].knot, 0));
  };
  std::vector<Vec> delta(knots.size(), Vec::Zero());
  std::vector<size_t> knot_step(knots.size(), 0);
  for (size_t j = 0; j < light_.size(); ++j) {
    const size_t k = knotOf(j);
    if (j == 0 || knotOf(j - 1) != k) {
      knot_step[k] = j;
      delta[k] = knots[k].x - light_[j].x;
    }
  }
  out.reserve(light_.size());
  for (size_t j = 0; j < light_.size(); ++j) {
    const Light& l = light_[j];
    const size_t k = knotOf(j);
    Vec d = delta[k];
    if (k + 1 < knots.size()) {
      const double a = betweenKnots(l.time_us, light_[knot_step[k]].time_us, light_[knot_step[k + 1]].time_us);
      d = (1.0 - a) * delta[k] + a * delta[k + 1];
    }
    out.push_back(smoothedPose(l, l.x + d, knots[k].P, Method::kFusedClosed, bias_known_ && j > 0));
  }
  return out;
}

void FusedFilter::save(StateWriter& w) const {
  w.mat(x_), w.mat(P_);
  w.optEncoder(prev_);
  w.f64(gyro_angle_rad_), w.f64(gyro_dt_s_), w.f64(last_rate_radps_);
  w.boolean(have_gyro_), w.boolean(bias_known_);
  w.f64(distance_m_), w.f64(still_s_), w.boolean(stop_counted_), w.f64(zupt_angle_rad_), w.f64(zupt_dt_s_);
  for (double v : {win_enc_yaw_rad_, win_gyro_rad_, win_gyro_dt_s_, win_abs_travel_m_, win_dist_m_}) w.f64(v);
  w.f64(foot_sum_mps_), w.f64(foot_dt_s_), w.f64(foot_enc_m_), w.i64(foot_n_);
  const FusedCounters& c = counters_;
  for (int64_t v : {c.zupt_updates, c.stops, c.heading_updates, c.foot_updates}) w.i64(v);
  StateWriter f;
  foot_.save(f);
  w.bytes(f.data());
  // Fiducials: counters, the last round and the observations not yet applied.
  for (int64_t v : {c.fiducial_fixes, c.fiducial_outliers, c.fiducial_unseeable, c.fiducial_late}) w.i64(v);
  w.i64(c.fiducial_recoveries), w.i64(fid_lost_rounds_);
  w.boolean(fid_last_round_us_.has_value());
  w.i64(fid_last_round_us_.value_or(0));
  w.i64(fid_pending_us_);
  w.i64(static_cast<int64_t>(fid_pending_.size()));
  for (const FiducialObs& o : fid_pending_) w.i64(o.index), w.f64(o.z.x()), w.f64(o.z.y());
}

bool FusedFilter::restore(StateReader& r) {
  r.mat(x_), r.mat(P_);
  prev_ = r.optEncoder();
  gyro_angle_rad_ = r.f64(), gyro_dt_s_ = r.f64(), last_rate_radps_ = r.f64();
  have_gyro_ = r.boolean(), bias_known_ = r.boolean();
  distance_m_ = r.f64(), still_s_ = r.f64(), stop_counted_ = r.boolean(), zupt_angle_rad_ = r.f64();
  zupt_dt_s_ = r.f64();
  for (double* v : {&win_enc_yaw_rad_, &win_gyro_rad_, &win_gyro_dt_s_, &win_abs_travel_m_, &win_dist_m_}) *v = r.f64();
  foot_sum_mps_ = r.f64(), foot_dt_s_ = r.f64(), foot_enc_m_ = r.f64();
  foot_n_ = r.i32in64();
  FusedCounters& c = counters_;
  for (int64_t* v : {&c.zupt_updates, &c.stops, &c.heading_updates, &c.foot_updates}) *v = r.i64();
  const std::vector<uint8_t> fb = r.bytes();
  StateReader fr(fb);
  if (!foot_.restore(fr) || !fr.atEnd()) return false;
  for (int64_t* v : {&c.fiducial_fixes, &c.fiducial_outliers, &c.fiducial_unseeable, &c.fiducial_late}) *v = r.i64();
  c.fiducial_recoveries = r.i64();
  fid_lost_rounds_ = static_cast<int>(std::clamp<int64_t>(r.i64(), 0, kRecoverRounds));
  const bool have_round = r.boolean();
  const int64_t round_us = r.i64();
  fid_last_round_us_ = have_round ? std::optional<int64_t>(round_us) : std::nullopt;
  fid_pending_us_ = r.i64();
  const int64_t n_pending = r.i64();
  if (n_pending < 0 || n_pending > 100000) return false;
  fid_pending_.clear();
  for (int64_t i = 0; i < n_pending; ++i) {
    FiducialObs o;
    o.index = static_cast<int32_t>(r.i64());
    o.z.x() = r.f64();
    o.z.y() = r.f64();
    // A checkpoint of another survey: its observations are not this survey's.
    if (o.index < 0 || static_cast<size_t>(o.index) >= fid_.markers.size()) {
      ++c.fiducial_late;
      continue;
    }
    fid_pending_.push_back(o);
  }
  // The smoother's history (offline only) starts again.
  rts_ = RtsSmoother<kFusedStates>();
  light_.clear();
  fix_jumps_.clear();
  F_acc_ = Mat::Identity();
  steps_since_knot_ = 0;
  across_gap_ = prev_.has_value();
  return r.ok() && x_.allFinite() && P_.allFinite();
}

}  // namespace mocart
