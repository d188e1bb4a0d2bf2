#include "mocart/sim/path.hpp"

#include "mocart/core/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mocart::sim {

void Path::addLine(double length) {
  if (length <= 0) return;
  seg_.push_back({length_, length, end_x_, end_y_, end_yaw_, 0.0});
  end_x_ += length * std::cos(end_yaw_);
  end_y_ += length * std::sin(end_yaw_);
  length_ += length;
}

void Path::addArc(double radius, double angle) {
  if (angle == 0.0) return;
  const double len = radius * std::abs(angle);
  const double k = (angle > 0 ? 1.0 : -1.0) / radius;
  seg_.push_back({length_, len, end_x_, end_y_, end_yaw_, k});
  const PathPoint e = [&] {
    Path tmp;
    tmp.seg_ = {seg_.back()};
    tmp.seg_.back().s0 = 0.0;
    tmp.length_ = len;
    return tmp.at(len);
  }();
  end_x_ = e.x_m;
  end_y_ = e.y_m;
  end_yaw_ = e.yaw_rad;
  length_ += len;
}

Path Path::straight(double length_m) {
  Path p;
  p.addLine(length_m);
  return p;
}

Path Path::rectangle(double long_m, double short_m, double corner_radius_m, bool clockwise) {
  const double side = clockwise ? -1.0 : 1.0;
  const double hl = 0.5 * long_m;
  std::vector<Eigen::Vector2d> pts{{0, 0}, {hl, 0}, {hl, side * short_m}, {-hl, side * short_m}, {-hl, 0}, {0, 0}};
  return fromWaypoints(pts, corner_radius_m);
}

Path Path::fromWaypoints(const std::vector<Eigen::Vector2d>& pts, double r) {
  if (pts.size() < 2) throw std::invalid_argument("a path needs at least two waypoints");
  Path p;
  const size_t n = pts.size();
  std::vector<double> trim_in(n, 0.0), trim_out(n, 0.0), turn(n, 0.0);
  for (size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector2d a = (pts[i] - pts[i - 1]).normalized();
    const Eigen::Vector2d b = (pts[i + 1] - pts[i]).normalized();
    turn[i] = std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
    trim_in[i] = trim_out[i] = r * std::tan(std::abs(turn[i]) / 2.0);
  }
  const Eigen::Vector2d d0 = pts[1] - pts[0];
  p.end_x_ = pts[0].x();
  p.end_y_ = pts[0].y();
  p.end_yaw_ = std::atan2(d0.y(), d0.x());
  for (size_t i = 0; i + 1 < n; ++i) {
    const double len = (pts[i + 1] - pts[i]).norm() - trim_out[i] - trim_in[i + 1];
    if (len < -1e-9) throw std::invalid_argument("corner radius too large for the waypoint spacing");
    p.addLine(std::max(0.0, len));
    if (i + 1 < n - 1) p.addArc(r, turn[i + 1]);
  }
  p.closed_ = (pts.front() - pts.back()).norm() < 1e-6;
  return p;
}

PathPoint Path::at(double s) const {
  PathPoint out;
  if (seg_.empty()) return out;
  const Segment* g = &seg_.front();
  if (s >= length_)
    g = &seg_.back();
  else if (s > 0) {
    auto it = std::upper_bound(seg_.begin(), seg_.end(), s, [](double v, const Segment& x) { return v < x.s0; });
    g = &*(it - 1);
  }
  double u = s - g->s0;
  double k = g->curvature;
  if (s < 0 || s > length_) {
    // Continue straight beyond either end.
    const PathPoint end = at(s < 0 ? 0.0 : length_);
    const double e = s < 0 ? s : s - length_;
    return {end.x_m + e * std::cos(end.yaw_rad), end.y_m + e * std::sin(end.yaw_rad), end.yaw_rad, 0.0};
  }
  if (k == 0.0) {
    out = {g->x0 + u * std::cos(g->yaw0), g->y0 + u * std::sin(g->yaw0), g->yaw0, 0.0};
  } else {
    const double yaw = g->yaw0 + k * u;
    out = {g->x0 + (std::sin(yaw) - std::sin(g->yaw0)) / k, g->y0 - (std::cos(yaw) - std::cos(g->yaw0)) / k, yaw, k};
  }
  return out;
}

double Path::maxAbsCurvature(double s0, double s1) const {
  if (s1 < s0) std::swap(s0, s1);
  double m = 0.0;
  for (const Segment& g : seg_) {
    if (g.s0 + g.length >= s0 && g.s0 <= s1) m = std::max(m, std::abs(g.curvature));
  }
  return m;
}

}  // namespace mocart::sim
