#include "mocart/core/fused.hpp"

#include "mocart/core/loop_closure.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/core/safe_math.hpp"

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
}  // namespace

FusedFilter::FusedFilter(WheelGeometry wheels, GyroCalibration gyro, FusedConfig cfg, FootConfig foot,
                         bool keep_history)
    : wheels_(wheels), gyro_(gyro), cfg_(cfg), foot_(std::move(foot)), keep_history_(keep_history) {
  P_(kFbias, kFbias) = gyro_.turn_on_bias_sd_radps * gyro_.turn_on_bias_sd_radps;
  P_(kFgyroScale, kFgyroScale) = cfg_.gyro_scale_sd * cfg_.gyro_scale_sd;
  P_(kFwheelScale, kFwheelScale) = cfg_.wheel_scale_sd * cfg_.wheel_scale_sd;
  const double drift_sd = cfg_.diameter_ratio_sd / wheels_.separation_m;
  P_(kFencDrift, kFencDrift) = drift_sd * drift_sd;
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
      // The encoder heading change over the window against the corrected gyro's.
      const double g = 1.0 + x_(kFgyroScale);
      const double u = win_gyro_rad_ - x_(kFbias) * win_gyro_dt_s_;
      Row H = Row::Zero();
      H(kFbias) = -sf * g * win_gyro_dt_s_;
      H(kFgyroScale) = sf * u;
      H(kFencDrift) = win_dist_m_;
      const double b = wheels_.separation_m;
      const double R = cfg_.roll_noise_m_per_sqrt_m * cfg_.roll_noise_m_per_sqrt_m * win_abs_travel_m_ / (b * b) +
                       std::pow(cfg_.scrub_fraction * win_enc_yaw_rad_, 2) + sf * sf * arw * arw * win_gyro_dt_s_;
      measure(H, win_enc_yaw_rad_ - sf * g * u - x_(kFencDrift) * win_dist_m_, R);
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
      const double v_enc = foot_enc_m_ / foot_dt_s_;
      Row H = Row::Zero();
      H(kFwheelScale) = v_enc;
      const double innovation = foot_sum_mps_ / foot_n_ - (1.0 + x_(kFwheelScale)) * v_enc;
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
  return rts_.size() * knot + light_.size() * sizeof(Light);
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
    }
    const Vec xs = l.x + d;
    CartPose p;
    p.time_us = l.time_us;
    p.method = Method::kFusedSmoothed;
    p.x_m = xs(kFx);
    p.y_m = xs(kFy);
    p.yaw_rad = xs(kFyaw);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) p.covariance[static_cast<size_t>(3 * r + c)] = knots[k].P(r, c);
    }
    p.forward_speed_mps = l.speed_mps;
    p.yaw_rate_radps = l.yaw_rate_radps;
    p.distance_m = l.distance_m * (1.0 + xs(kFwheelScale)) / (1.0 + l.x(kFwheelScale));
    p.valid = valid && j > 0;
    out.push_back(p);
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
  applyEndConstraint<kFusedStates>(x, P, c, kFx, kFy, kFyaw, nullptr);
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
    const Vec xs = l.x + d;
    CartPose p;
    p.time_us = l.time_us;
    p.method = Method::kFusedClosed;
    p.x_m = xs(kFx);
    p.y_m = xs(kFy);
    p.yaw_rad = xs(kFyaw);
    for (int r = 0; r < 3; ++r) {
      for (int q = 0; q < 3; ++q) p.covariance[static_cast<size_t>(3 * r + q)] = knots[k].P(r, q);
    }
    p.forward_speed_mps = l.speed_mps;
    p.yaw_rate_radps = l.yaw_rate_radps;
    p.distance_m = l.distance_m * (1.0 + xs(kFwheelScale)) / (1.0 + l.x(kFwheelScale));
    p.valid = bias_known_ && j > 0;
    out.push_back(p);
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
  // The smoother's history (offline only) starts again.
  rts_ = RtsSmoother<kFusedStates>();
  light_.clear();
  F_acc_ = Mat::Identity();
  steps_since_knot_ = 0;
  across_gap_ = prev_.has_value();
  return r.ok() && x_.allFinite() && P_.allFinite();
}

}  // namespace mocart
