// The paper's accuracy metrics (Eq. 6-8) and their aggregation over trials.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace mocart {

/// Eq. 6: forward (distance) error of a straight walk, percent of the true distance; signed (estimate - truth).
double forwardErrorPct(double estimated_m, double true_m);
/// Eq. 7: return position error d_e / L, percent: distance between estimated and true end positions over the path
/// length.
double returnPositionErrorPct(const Eigen::Vector2d& est_end_m, const Eigen::Vector2d& true_end_m, double length_m);
/// Eq. 8: absolute heading error at the end, degrees, wrapped to [0, 180].
double absHeadingErrorDeg(double est_yaw_rad, double true_yaw_rad);

struct Stats {
  int n = 0;
  double mean = 0.0;
  double sd = 0.0;  ///< sample standard deviation (n - 1); 0 for n < 2
  double min = 0.0;
  double max = 0.0;
};
Stats stats(const std::vector<double>& v);
/// The median (the mean of the two middle values for an even count); NaN for none.
double median(std::vector<double> v);

/// The 2-sigma ellipse of a cloud of 2D points (the paper's return-error plots).
struct Ellipse {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double semi_major = 0.0, semi_minor = 0.0;  ///< 2-sigma semi-axes
  double angle_rad = 0.0;                     ///< of the major axis from x
};
Ellipse twoSigmaEllipse(const std::vector<Eigen::Vector2d>& pts);

}  // namespace mocart
