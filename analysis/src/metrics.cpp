#include "mocart/analysis/metrics.hpp"

#include "mocart/core/geometry.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace mocart {

double forwardErrorPct(double estimated_m, double true_m) { return 100.0 * (estimated_m - true_m) / true_m; }

double returnPositionErrorPct(const Eigen::Vector2d& est_end_m, const Eigen::Vector2d& true_end_m, double length_m) {
  return 100.0 * (est_end_m - true_end_m).norm() / length_m;
}

double absHeadingErrorDeg(double est_yaw_rad, double true_yaw_rad) {
  return std::abs(rad2deg(wrapAngle(est_yaw_rad - true_yaw_rad)));
}

Stats stats(const std::vector<double>& v) {
  Stats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / s.n;
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.sd = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : 0.0;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}

Ellipse twoSigmaEllipse(const std::vector<Eigen::Vector2d>& pts) {
  Ellipse e;
  if (pts.empty()) return e;
  for (const auto& p : pts) e.center += p;
  e.center /= static_cast<double>(pts.size());
  if (pts.size() < 2) return e;
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (const auto& p : pts) C += (p - e.center) * (p - e.center).transpose();
  C /= static_cast<double>(pts.size() - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
  const Eigen::Vector2d ev = es.eigenvalues().cwiseMax(0.0);  // ascending
  e.semi_major = 2.0 * std::sqrt(ev(1));
  e.semi_minor = 2.0 * std::sqrt(ev(0));
  const Eigen::Vector2d major = es.eigenvectors().col(1);
  e.angle_rad = std::atan2(major.y(), major.x());
  return e;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  if (v.size() % 2 == 1) return v[mid];
  const double hi = v[mid];
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
}

}  // namespace mocart
