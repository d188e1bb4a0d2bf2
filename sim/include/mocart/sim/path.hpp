// Cart paths for simulation: straight lines and arcs joined tangentially, parametrised by arc length.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace mocart::sim {

struct PathPoint {
  double x_m = 0, y_m = 0, yaw_rad = 0;  ///< world frame; yaw unwrapped
  double curvature_1pm = 0;              ///< signed curvature, 1/m (left turn positive)
};

class Path {
 public:
  /// A straight line of the given length along world x.
  static Path straight(double length_m);
  /// The paper's corridor loop: a long_m x short_m rectangle with rounded corners, starting and ending in the middle
  /// of a long side, heading +x; clockwise turns right (the loop lies at y < 0), counter-clockwise left.
  static Path rectangle(double long_m, double short_m, double corner_radius_m, bool clockwise);
  /// Straight segments through waypoints, every interior corner rounded with the given radius.
  static Path fromWaypoints(const std::vector<Eigen::Vector2d>& pts, double corner_radius_m);

  PathPoint at(double s_m) const;  ///< beyond either end the path continues straight
  double length() const { return length_; }
  bool closed() const { return closed_; }
  /// Largest |curvature| on [s0, s1], sampled.
  double maxAbsCurvature(double s0, double s1) const;

 private:
  struct Segment {
    double s0, length, x0, y0, yaw0, curvature;
  };
  void addLine(double length);
  void addArc(double radius, double angle);  // angle signed: left positive
  std::vector<Segment> seg_;
  double length_ = 0.0;
  double end_x_ = 0, end_y_ = 0, end_yaw_ = 0;
  bool closed_ = false;
};

}  // namespace mocart::sim
