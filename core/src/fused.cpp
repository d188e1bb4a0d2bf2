#include "mocart/core/fused.hpp"

#include "mocart/core/loop_closure.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/core/safe_math.hpp"

#include <Eigen/Dense>

#include <algorithm>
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
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p.covariance[static_cast<size_t>(3 * r + c)] = P(r, c);
  }
  p.forward_speed_mps = l.speed_mps;
  p.yaw_rate_radps = l.yaw_rate_radps;
  p.distance_m = l.distance_m * (1.0 + xs(kFwheelScale)) / (1.0 + l.x(kFwheelScale));
  p.valid = valid;
  return p;
}
}  // namespace

FusedFilter::FusedFilter(WheelGeometry wheels, GyroCalibration gyro, FusedConfig cfg, FootConfig foot,
                         bool keep_history)
    : wheels_(wheels), gyro_(gyro), cfg_(cfg), foot_(std::move(foot)), keep_history_(keep_history) {
  P_(kFbias, kFbias) = gyro_.turn_on_bias_sd_radps * gyro_.turn_on_bias_sd_radps;
  P_(kFgyroScale, kFgyroScale) = cfg_.gyro_scale_sd * cfg_.gyro_scale_sd;
  P_(kFwheelScale, kFwheelScale) = cfg_.wheel_scale_sd * cfg_.wheel_scale_sd;
  const double drift_sd = cfg_.diameter_ratio_sd / wheels_.separation_m;
  P_(kFencDrift, kFencDrift) = drift_sd * drift_sd;
  x_(kFfootBias) = cfg_.foot_speed_bias;
  P_(kFfootBias, kFfootBias) = cfg_.foot_speed_bias_sd * cfg_.foot_speed_bias_sd;
  P_(kFencScale, kFencScale) = cfg_.separation_sd * cfg_.separation_sd;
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

bool FusedFilter::applyFixes(int64_t t_us, double ds, double dyaw, double dt) {
  std::vector<FiducialObs> obs;
  obs.swap(fid_pending_);
  // The frame was taken back_s before this step's end: the pose then is this one less that part of the step's
  // motion (constant speed and turn rate over the step), so its Jacobian is the pose's with a small heading term.
  const double back_s = usToSeconds(satSub(t_us, fid_pending_us_));
  if (!(back_s <= dt + kFixMaxLateS) || back_s < -kFixMaxLateS) {
    counters_.fiducial_late += static_cast<int64_t>(obs.size());
    return false;
  }
  const double v = dt > 0.0 ? ds / dt : 0.0, w = dt > 0.0 ? dyaw / dt : 0.0;
  const double yaw = x_(kFyaw) - w * back_s, mid = x_(kFyaw) - 0.5 * w * back_s;
  const double px = x_(kFx) - v * back_s * std::cos(mid), py = x_(kFy) - v * back_s * std::sin(mid);
  const double dpx_dyaw = v * back_s * std::sin(mid), dpy_dyaw = -v * back_s * std::cos(mid);
  const double c = std::cos(yaw), s = std::sin(yaw);
  // Per marker: innovation (seen - predicted, cart frame x, y) and its 2 x 7 Jacobian; unseeable ones dropped.
  const MocapView& vw = fid_.view;
  const double mg = fid_.view_margin_m;
  using H2 = Eigen::Matrix<double, 2, kFusedStates>;
  std::vector<Eigen::Vector2d> nu;
  std::vector<H2> H;
  for (const FiducialObs& o : obs) {
    const Eigen::Vector3d& sw = fid_.markers[static_cast<size_t>(o.index)].world_m;
    const double dx = sw.x() - px, dy = sw.y() - py;
    const Eigen::Vector2d pred(c * dx + s * dy, -s * dx + c * dy);
    if (!(pred.x() >= vw.min_x_m - mg && pred.x() <= vw.max_x_m + mg && std::abs(pred.y()) <= vw.half_width_m + mg &&
          sw.z() <= vw.max_z_m + mg)) {
      ++counters_.fiducial_unseeable;
      continue;
    }
    H2 h = H2::Zero();
    // d pred / d(px, py, yaw at the frame), then the chain to the state's (x, y, yaw).
    const double dx_px = -c, dx_py = -s, dy_px = s, dy_py = -c, dx_yaw = pred.y(), dy_yaw = -pred.x();
    h(0, kFx) = dx_px, h(0, kFy) = dx_py, h(0, kFyaw) = dx_yaw + dx_px * dpx_dyaw + dx_py * dpy_dyaw;
    h(1, kFx) = dy_px, h(1, kFy) = dy_py, h(1, kFyaw) = dy_yaw + dy_px * dpx_dyaw + dy_py * dpy_dyaw;
    nu.push_back(o.z - pred);
    H.push_back(h);
  }
  // Noise: the survey (each marker its own) and the cameras' shake (the same on every marker of a frame).
  const double own2 = fid_.position_sd_m * fid_.position_sd_m, shake2 = fid_.shake_sd_m * fid_.shake_sd_m;
  const double gate = gate2d(fid_.gate_sigma);
  auto stack = [&](Eigen::MatrixXd& Hs, Eigen::VectorXd& ns, Eigen::MatrixXd& R) {
    const Eigen::Index n = static_cast<Eigen::Index>(nu.size());
    Hs.resize(2 * n, kFusedStates), ns.resize(2 * n), R.resize(2 * n, 2 * n);
    for (Eigen::Index i = 0; i < n; ++i) {
      Hs.block(2 * i, 0, 2, kFusedStates) = H[static_cast<size_t>(i)];
      ns.segment(2 * i, 2) = nu[static_cast<size_t>(i)];
      for (Eigen::Index j = 0; j < n; ++j) {
        R.block(2 * i, 2 * j, 2, 2) = (shake2 + (i == j ? own2 : 0.0)) * Eigen::Matrix2d::Identity();
      }
    }
  };
  Eigen::MatrixXd Hs, R, S;
  Eigen::VectorXd ns;
  // Alone: marker i against the estimate (squared Mahalanobis distance).
  auto alone = [&](size_t i) {
    const Eigen::Matrix2d Si = H[i] * P_ * H[i].transpose() + (own2 + shake2) * Eigen::Matrix2d::Identity();
    return nu[i].dot(Si.ldlt().solve(nu[i]));
  };
  // Against the others (three or more): the marker whose innovation the rest predict worst, and its distance.
  auto worstAgainstOthers = [&]() {
    stack(Hs, ns, R);
    S = Hs * P_ * Hs.transpose() + R;
    const Eigen::Index n = static_cast<Eigen::Index>(nu.size());
    double worst = -1.0;
    Eigen::Index worst_i = -1;
    for (Eigen::Index i = 0; i < n; ++i) {
      // The others' rows and columns (all but 2i, 2i+1), then the conditional of marker i given them.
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
      const double d2 = r.dot(C.ldlt().solve(r));
      if (d2 > worst) worst = d2, worst_i = i;
    }
    return std::make_pair(worst, worst_i);
  };
  // Lost: three or more markers that agree with each other and all disagree with the estimate. For a moment that is
  // a moved cluster (outliers); for kRecoverRounds rounds in a row it is the estimate: its pose covariance is widened
  // to the innovations' size and the round is used.
  bool all_fail = nu.size() >= 3;
  for (size_t i = 0; all_fail && i < nu.size(); ++i) all_fail = alone(i) > gate;
  if (all_fail && worstAgainstOthers().first <= gate) {
    if (++fid_lost_rounds_ < kRecoverRounds) {
      counters_.fiducial_outliers += static_cast<int64_t>(nu.size());
      return false;
    }
    // The heading's share: the largest innovation over the markers' mean range (the heading column of H), 1 m at
    // least.
    double e2 = 0.0, range = 0.0;
    for (size_t i = 0; i < nu.size(); ++i) {
      e2 = std::max(e2, nu[i].squaredNorm());
      range += H[i].col(kFyaw).norm() / static_cast<double>(nu.size());
    }
    range = std::max(range, kRecoverMinRangeM);
    P_(kFx, kFx) += e2;
    P_(kFy, kFy) += e2;
    P_(kFyaw, kFyaw) += e2 / (range * range);
    ++counters_.fiducial_recoveries;
  } else {
    for (size_t i = 0; i < nu.size();) {
      if (alone(i) > gate) {
        ++counters_.fiducial_outliers;
        nu.erase(nu.begin() + static_cast<std::ptrdiff_t>(i));
        H.erase(H.begin() + static_cast<std::ptrdiff_t>(i));
      } else {
        ++i;
      }
    }
  }
  // Against the others, one at a time.
  while (nu.size() >= 3) {
    const auto [worst, worst_i] = worstAgainstOthers();
    if (!(worst > gate)) break;
    ++counters_.fiducial_outliers;
    nu.erase(nu.begin() + worst_i);
    H.erase(H.begin() + worst_i);
  }
  if (nu.empty()) return false;
  // One joint update with the shared shake.
  stack(Hs, ns, R);
  S = Hs * P_ * Hs.transpose() + R;
  const Eigen::MatrixXd K = P_ * Hs.transpose() * S.ldlt().solve(Eigen::MatrixXd::Identity(S.rows(), S.cols()));
  x_ += K * ns;
  const Mat I_KH = Mat::Identity() - K * Hs;
  P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();
  counters_.fiducial_fixes += static_cast<int64_t>(nu.size());
  fid_lost_rounds_ = 0;
  return true;
}

void FusedFilter::measure(const Eigen::Matrix<double, 1, kFusedStates>& H, double innovation, double R) {
  const double S = (H * P_ * H.transpose())(0, 0) + R;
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
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p.covariance[static_cast<size_t>(3 * r + c)] = P_(r, c);
  }
  p.distance_m = distance_m_;
  p.valid = valid;
  return p;
}

CartPose FusedFilter::update(const EncoderSample& e, bool rebase) {
  if (!prev_) {
    prev_ = e;
    gyro_angle_rad_ = gyro_dt_s_ = 0.0;
    counters_.fiducial_late += static_cast<int64_t>(fid_pending_.size());  // no pose to fix yet
    fid_pending_.clear();
    CartPose p = pose(e.time_us, false);
    record(e.time_us, true, p);
    return p;
  }
  const int64_t dl = rebase ? 0 : satSub(e.left_count, prev_->left_count);
  const int64_t dr = rebase ? 0 : satSub(e.right_count, prev_->right_count);
  const double dt = usToSeconds(satSub(e.time_us, prev_->time_us));
  prev_ = e;
  const WheelTravel w = wheelTravel(dl, dr, wheels_);
  const double ds_enc = 0.5 * (w.left_m + w.right_m);
  const double enc_dyaw = (w.right_m - w.left_m) / wheels_.separation_m;
  const double A = gyro_angle_rad_, T = gyro_dt_s_;
  gyro_angle_rad_ = gyro_dt_s_ = 0.0;
  const bool across_gap = across_gap_ && !rebase;  // the first step after a resume
  across_gap_ = false;
  if (across_gap) bias_known_ = false;  // decided again below from the inflated bias variance

  const bool still = dl == 0 && dr == 0 && !rebase;
  if (still) {
    still_s_ += dt;
  } else {
    zupt_angle_rad_ = zupt_dt_s_ = 0.0;  // the leftover of a stop (under one batch) is dropped
    still_s_ = 0.0;
    stop_counted_ = false;
  }
  const bool zupt = still && still_s_ >= cfg_.zupt_still_s && T > 0.0;
  const double sf = gyro_.scale_factor;
  const double arw = gyro_.arw_rad_per_sqrt_s, rrw = gyro_.rate_random_walk_radps_per_sqrt_s;

  // ---- Predict.
  Mat F = Mat::Identity();
  Mat Q = Mat::Zero();
  Q(kFbias, kFbias) = rrw * rrw * std::max(dt, T);
  double ds = 0.0, dyaw = 0.0;
  // A step of ds along the mean heading with heading change dyaw: the Jacobians both kinds of step share, the noise
  // var_yaw on the heading change and each wheel's rolling noise on the distance. Returns (cos, sin) of the mean
  // heading.
  auto step = [&](double var_yaw) {
    const double mid = x_(kFyaw) + 0.5 * dyaw;
    const double c = std::cos(mid), s = std::sin(mid);
    F(kFx, kFyaw) = -ds * s;
    F(kFy, kFyaw) = ds * c;
    F(kFx, kFwheelScale) = c * ds_enc;
    F(kFy, kFwheelScale) = s * ds_enc;
    const double roll2 = cfg_.roll_noise_m_per_sqrt_m * cfg_.roll_noise_m_per_sqrt_m;
    const double var_ds = 0.25 * roll2 * (std::abs(w.left_m) + std::abs(w.right_m));
    Eigen::Matrix<double, kFusedStates, 2> G = Eigen::Matrix<double, kFusedStates, 2>::Zero();
    G(kFx, 0) = c;
    G(kFy, 0) = s;
    G(kFx, 1) = -0.5 * ds * s;
    G(kFy, 1) = 0.5 * ds * c;
    G(kFyaw, 1) = 1.0;
    Q += G * Eigen::Vector2d(var_ds, var_yaw).asDiagonal() * G.transpose();
    x_(kFx) += ds * c;
    x_(kFy) += ds * s;
    x_(kFyaw) += dyaw;
    return std::pair<double, double>(c, s);
  };
  if (!zupt && across_gap) {
    // Across the gap the gyro saw only the last part: the heading change is the encoders' (scrubbing and rolling
    // noise), plus the gyro's random walks over the gap; the bias variance grows by its random walk (Q above).
    dyaw = enc_dyaw;
    ds = (1.0 + x_(kFwheelScale)) * ds_enc;
    const double b = wheels_.separation_m;
    const double roll2 = cfg_.roll_noise_m_per_sqrt_m * cfg_.roll_noise_m_per_sqrt_m;
    step(roll2 * (std::abs(w.left_m) + std::abs(w.right_m)) / (b * b) + std::pow(cfg_.scrub_fraction * enc_dyaw, 2) +
         sf * sf * arw * arw * dt + sf * sf * rrw * rrw * dt * dt * dt / 3.0);
  } else if (!zupt) {
    const double g = 1.0 + x_(kFgyroScale);
    const double u = A - x_(kFbias) * T;
    dyaw = sf * g * u;
    ds = (1.0 + x_(kFwheelScale)) * ds_enc;
    // Noise: the gyro's angle random walk on the heading change, each wheel's rolling noise on the distance.
    const auto [c, s] = step(sf * sf * arw * arw * T);
    // d(dyaw)/d(bias, gyro scale); d(ds)/d(wheel scale).
    const double dyaw_db = -sf * g * T, dyaw_dg = sf * u;
    F(kFx, kFbias) = -0.5 * ds * s * dyaw_db;
    F(kFy, kFbias) = 0.5 * ds * c * dyaw_db;
    F(kFx, kFgyroScale) = -0.5 * ds * s * dyaw_dg;
    F(kFy, kFgyroScale) = 0.5 * ds * c * dyaw_dg;
    F(kFyaw, kFbias) = dyaw_db;
    F(kFyaw, kFgyroScale) = dyaw_dg;
  }
  P_ = F * P_ * F.transpose() + Q;
  distance_m_ += ds;
  if (keep_history_) {
    F_acc_ = F * F_acc_;
    x_prior_ = x_;
    P_prior_ = P_;
  }

  // ---- Measure.
  bool measured = false;
  using Row = Eigen::Matrix<double, 1, kFusedStates>;
  if (zupt) {
    // Still: the gyro reads its bias alone (raw units), with its angle random walk.
    zupt_angle_rad_ += A;
    zupt_dt_s_ += T;
    if (zupt_dt_s_ >= kZuptBatchS) {
      if (!stop_counted_) ++counters_.stops;  // the first update of this stop
      stop_counted_ = true;
      Row H = Row::Zero();
      H(kFbias) = zupt_dt_s_;
      measure(H, zupt_angle_rad_ - x_(kFbias) * zupt_dt_s_, arw * arw * zupt_dt_s_);
      zupt_angle_rad_ = zupt_dt_s_ = 0.0;
      ++counters_.zupt_updates;
      bias_known_ = true;
      measured = true;
    }
  }
  if (still || rebase || across_gap) {
    win_enc_yaw_rad_ = win_gyro_rad_ = win_gyro_dt_s_ = win_abs_travel_m_ = win_dist_m_ = 0.0;
  } else {
    win_enc_yaw_rad_ += enc_dyaw;
    win_gyro_rad_ += A;
    win_gyro_dt_s_ += T;
    win_abs_travel_m_ += std::abs(w.left_m) + std::abs(w.right_m);
    win_dist_m_ += ds_enc;
    if (std::abs(win_dist_m_) >= kHeadingWindowM && win_gyro_dt_s_ > 0.0) {
      // The encoder heading change over the window against the corrected gyro's, the encoders' heading scaled by
      // their own scale error (the separation's) and drifting by the diameter ratio's.
      const double g = 1.0 + x_(kFgyroScale), es = 1.0 + x_(kFencScale);
      const double u = win_gyro_rad_ - x_(kFbias) * win_gyro_dt_s_;
      Row H = Row::Zero();
      H(kFbias) = -es * sf * g * win_gyro_dt_s_;
      H(kFgyroScale) = es * sf * u;
      H(kFencScale) = sf * g * u;
      H(kFencDrift) = win_dist_m_;
      const double b = wheels_.separation_m;
      const double R = cfg_.roll_noise_m_per_sqrt_m * cfg_.roll_noise_m_per_sqrt_m * win_abs_travel_m_ / (b * b) +
                       std::pow(cfg_.scrub_fraction * win_enc_yaw_rad_, 2) + sf * sf * arw * arw * win_gyro_dt_s_;
      measure(H, win_enc_yaw_rad_ - es * sf * g * u - x_(kFencDrift) * win_dist_m_, R);
      ++counters_.heading_updates;
      measured = true;
      win_enc_yaw_rad_ = win_gyro_rad_ = win_gyro_dt_s_ = win_abs_travel_m_ = win_dist_m_ = 0.0;
    }
  }
  // Foot-referenced speed: the mean over the window against the scaled encoder speed.
  if (across_gap) {
    foot_sum_mps_ = foot_dt_s_ = foot_enc_m_ = 0.0;  // the window does not span the gap
    foot_n_ = 0;
  } else {
    foot_enc_m_ += ds_enc;
    foot_dt_s_ += dt;
  }
  if (foot_dt_s_ >= kFootWindowS) {
    if (foot_n_ >= kFootMinFrames && foot_enc_m_ >= kFootMinTravelM) {
      // The foot measures the true speed (1 + wheel scale) v_enc times its own bias (1 + foot bias).
      const double v_enc = foot_enc_m_ / foot_dt_s_;
      const double k = 1.0 + x_(kFwheelScale), b = 1.0 + x_(kFfootBias);
      Row H = Row::Zero();
      H(kFwheelScale) = b * v_enc;
      H(kFfootBias) = k * v_enc;
      const double innovation = foot_sum_mps_ / foot_n_ - k * b * v_enc;
      const double R = cfg_.foot_speed_noise_mps * cfg_.foot_speed_noise_mps;
      const double S = (H * P_ * H.transpose())(0, 0) + R;
      if (innovation * innovation <= kGateSigma * kGateSigma * S) {
        measure(H, innovation, R);
        ++counters_.foot_updates;
        measured = true;
      }
    }
    foot_sum_mps_ = foot_dt_s_ = foot_enc_m_ = 0.0;
    foot_n_ = 0;
  }
  // Fiducials seen since the previous step: absolute fixes of the pose.
  fixed_this_step_ = !fid_pending_.empty() && applyFixes(e.time_us, ds, dyaw, dt);
  if (fixed_this_step_) measured = true;
  if (std::sqrt(P_(kFbias, kFbias)) <= kValidBiasFraction * gyro_.turn_on_bias_sd_radps) bias_known_ = true;

  CartPose p = pose(e.time_us, bias_known_ && (have_gyro_ || still));
  p.forward_speed_mps = dt > 0 ? ds / dt : 0.0;
  p.yaw_rate_radps = zupt || !have_gyro_ ? 0.0 : sf * (1.0 + x_(kFgyroScale)) * (last_rate_radps_ - x_(kFbias));
  record(e.time_us, measured, p);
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
      // Between two knots only predictions: the correction varies smoothly; interpolate it in time.
      const double t0 = static_cast<double>(light_[knot_step[k]].time_us);
      const double t1 = static_cast<double>(light_[knot_step[k + 1]].time_us);
      const double a = t1 > t0 ? (static_cast<double>(l.time_us) - t0) / (t1 - t0) : 0.0;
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
      // Between two knots only predictions: the correction varies smoothly; interpolated in time (as smoothed()).
      const double t0 = static_cast<double>(light_[knot_step[k]].time_us);
      const double t1 = static_cast<double>(light_[knot_step[k + 1]].time_us);
      const double a = t1 > t0 ? (static_cast<double>(l.time_us) - t0) / (t1 - t0) : 0.0;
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
