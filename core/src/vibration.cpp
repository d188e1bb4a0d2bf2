#include "mocart/core/vibration.hpp"

#include "mocart/core/geometry.hpp"
#include "mocart/core/registry.hpp"

#include <algorithm>
#include <cmath>

namespace mocart {

namespace {
/// A reference is used once it has been in view this fraction of highpass_s (its fit needs some history).
constexpr double kWarmupFraction = 0.2;
/// The fits' slope prior: as if the samples spread (this fraction of highpass_s)^2 more in time.
constexpr double kRidgeFraction = 0.5;

double ridgeOf(const VibrationConfig& v) { return std::pow(kRidgeFraction * v.highpass_s, 2); }

/// A world-frame vector in the cart frame of a pose with heading yaw (a direction: no translation).
Eigen::Vector3d toCart(double yaw, const Eigen::Vector3d& w) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * w.x() + s * w.y(), -s * w.x() + c * w.y(), w.z()};
}
}  // namespace

ReferenceMarkers::ReferenceMarkers(const VibrationConfig& v, const FiducialConfig& f) {
  for (const FixedMarker& m : f.markers) add(m.label);
  for (const std::string& l : v.stationary_labels) add(l);
}

void DriftFit::advance(double dt_s, double tau_s) {
  // Shift the time origin by dt (u -> u - dt), then decay.
  s2 = s2 - 2.0 * dt_s * s1 + dt_s * dt_s * s0;
  s1 = s1 - dt_s * s0;
  sux = sux - dt_s * sx;
  const double k = std::exp(-dt_s / tau_s);
  s0 *= k, s1 *= k, s2 *= k, sx *= k, sux *= k;
}

void DriftFit::merge(const DriftFit& o) { s0 += o.s0, s1 += o.s1, s2 += o.s2, sx += o.sx, sux += o.sux; }

Eigen::Vector3d DriftFit::value(double ridge_s2) const {
  if (s0 <= 0.0) return Eigen::Vector3d::Constant(kNaN);
  // Weighted least squares x = a + b u with the prior ridge on b: minimise sum w (x - a - b u)^2 + ridge s0 b^2.
  const double s2r = s2 + ridge_s2 * s0;
  const double det = s0 * s2r - s1 * s1;
  if (!(det > 0.0)) return sx / s0;
  return (s2r * sx - s1 * sux) / det;
}

VibrationEstimator::VibrationEstimator(const VibrationConfig& v, const FiducialConfig& f)
    : cfg_(v), refs_(v, f), state_(refs_.size()) {}

double VibrationEstimator::warmupSeconds() const { return kWarmupFraction * cfg_.highpass_s; }

void VibrationEstimator::reset() { std::fill(state_.begin(), state_.end(), Ref{}); }

std::optional<VibrationEstimate> VibrationEstimator::update(const MocapFrame& f, const CartPose& pose) {
  if (!refs_.any()) return std::nullopt;
  const std::vector<int>& idx = refs_.resolve(f);
  const int64_t t = f.time_us;
  const int64_t gap_us = static_cast<int64_t>(std::llround(cfg_.highpass_s * 1e6));
  const int64_t warm_us = static_cast<int64_t>(std::llround(warmupSeconds() * 1e6));
  const double ridge = ridgeOf(cfg_);
  VibrationEstimate e;
  e.time_us = t;
  e.frame_number = f.frame_number;
  e.method = pose.method;
  bool in_view = false;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int used = 0;
  for (size_t i = 0; i < idx.size(); ++i) {
    if (idx[i] < 0) continue;
    const Marker& m = f.markers[i];
    if (!m.visible || !m.p_m.allFinite()) continue;
    in_view = true;
    if (!pose.valid) continue;
    const Eigen::Vector3d w = cartToWorld(pose.x_m, pose.y_m, pose.yaw_rad, m.p_m);
    Ref& r = state_[static_cast<size_t>(idx[i])];
    if (!r.seen || t <= r.last_us || t - r.last_us > gap_us) {
      // First sight, or back after a gap (or time went back): its history starts over.
      r = Ref{};
      r.seen = true;
      r.first_us = r.last_us = t;
      r.fit.add(w);
      continue;
    }
    r.fit.advance(static_cast<double>(t - r.last_us) * 1e-6, cfg_.highpass_s);
    if (t - r.first_us >= warm_us) {
      sum += w - r.fit.value(ridge);  // from its past only: the fit predicts where it stands now
      ++used;
    }
    r.fit.add(w);
    r.last_us = t;
  }
  if (!in_view) return std::nullopt;
  e.references = used;
  e.valid = used > 0 && used >= cfg_.min_references;
  if (e.valid) e.offset_m = toCart(pose.yaw_rad, sum / used);
  return e;
}

VibrationFrame sightReferences(const MocapFrame& f, const CartPose& pose, ReferenceMarkers& refs) {
  VibrationFrame v;
  v.time_us = f.time_us;
  v.frame_number = f.frame_number;
  v.method = pose.method;
  v.yaw_rad = pose.yaw_rad;
  v.posed = pose.valid;
  if (!refs.any()) return v;
  const std::vector<int>& idx = refs.resolve(f);
  for (size_t i = 0; i < idx.size(); ++i) {
    const Marker& m = f.markers[i];
    if (idx[i] < 0 || !m.visible || !m.p_m.allFinite()) continue;
    v.sightings.push_back(
        {idx[i], pose.valid ? cartToWorld(pose.x_m, pose.y_m, pose.yaw_rad, m.p_m) : Eigen::Vector3d::Constant(kNaN)});
  }
  return v;
}

std::vector<VibrationEstimate> estimateVibrationTwoSided(const std::vector<VibrationFrame>& frames,
                                                         const VibrationConfig& v, size_t num_references) {
  // Per reference, its sightings (frame index, world position) in time order, cut into stretches at gaps longer
  // than highpass_s. In each stretch, a forward pass gives every sighting the fit of those before it and a backward
  // pass the fit of those after it; their sum is the two-sided fit (the sighting itself left out).
  const double tau = v.highpass_s, ridge = ridgeOf(v);
  const int64_t gap_us = static_cast<int64_t>(std::llround(tau * 1e6));
  const int64_t warm_us = static_cast<int64_t>(std::llround(kWarmupFraction * tau * 1e6));
  struct Sight {
    size_t frame;
    Eigen::Vector3d w;
  };
  std::vector<std::vector<Sight>> by_ref(num_references);
  for (size_t k = 0; k < frames.size(); ++k) {
    if (!frames[k].posed) continue;
    for (const ReferenceSighting& s : frames[k].sightings) {
      if (s.reference < 0 || static_cast<size_t>(s.reference) >= num_references || !s.world_m.allFinite()) continue;
      std::vector<Sight>& r = by_ref[static_cast<size_t>(s.reference)];
      if (!r.empty() && frames[r.back().frame].time_us >= frames[k].time_us) continue;  // one per instant
      r.push_back({k, s.world_m});
    }
  }
  std::vector<Eigen::Vector3d> sum(frames.size(), Eigen::Vector3d::Zero());
  std::vector<int> used(frames.size(), 0);
  for (const std::vector<Sight>& r : by_ref) {
    size_t a = 0;
    while (a < r.size()) {
      size_t b = a + 1;  // the stretch [a, b)
      while (b < r.size() && frames[r[b].frame].time_us - frames[r[b - 1].frame].time_us <= gap_us) ++b;
      const int64_t span = frames[r[b - 1].frame].time_us - frames[r[a].frame].time_us;
      if (b - a >= 2 && span >= warm_us) {
        std::vector<DriftFit> fwd(b - a);
        DriftFit fit;
        for (size_t i = a; i < b; ++i) {
          if (i > a)
            fit.advance(static_cast<double>(frames[r[i].frame].time_us - frames[r[i - 1].frame].time_us) * 1e-6, tau);
          fwd[i - a] = fit;
          fit.add(r[i].w);
        }
        fit = DriftFit{};
        for (size_t i = b; i-- > a;) {
          if (i + 1 < b) {
            // Backward in time: u is measured the other way, so advancing by dt moves the origin back in time.
            fit.advance(static_cast<double>(frames[r[i + 1].frame].time_us - frames[r[i].frame].time_us) * 1e-6, tau);
          }
          DriftFit both = fit;
          // The backward fit's u runs backwards in time: flip its sign to merge it with the forward fit's.
          both.s1 = -both.s1;
          both.sux = -both.sux;
          both.merge(fwd[i - a]);
          const size_t k = r[i].frame;
          sum[k] += r[i].w - both.value(ridge);
          ++used[k];
          fit.add(r[i].w);
        }
      }
      a = b;
    }
  }
  std::vector<VibrationEstimate> out;
  for (size_t k = 0; k < frames.size(); ++k) {
    const VibrationFrame& f = frames[k];
    if (f.sightings.empty()) continue;
    VibrationEstimate e;
    e.time_us = f.time_us;
    e.frame_number = f.frame_number;
    e.method = f.method;
    e.references = used[k];
    e.valid = f.posed && used[k] > 0 && used[k] >= v.min_references;
    if (e.valid) e.offset_m = toCart(f.yaw_rad, sum[k] / used[k]);
    out.push_back(e);
  }
  return out;
}

void removeVibration(MocapFrame& f, const Eigen::Vector3d& offset_cart) {
  for (Marker& m : f.markers) {
    if (m.visible && m.p_m.allFinite()) m.p_m -= offset_cart;
  }
}

}  // namespace mocart
