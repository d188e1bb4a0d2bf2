// Small planar geometry helpers.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace mocart {

constexpr double kPi = 3.14159265358979323846;

/// Wrap an angle into (-pi, pi].
inline double wrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}
inline double deg2rad(double d) { return d * kPi / 180.0; }
inline double rad2deg(double r) { return r * 180.0 / kPi; }

/// World point of a point given in the cart frame (planar pose x, y, yaw; z passes through).
inline Eigen::Vector3d cartToWorld(double x, double y, double yaw, const Eigen::Vector3d& p_cart) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {x + c * p_cart.x() - s * p_cart.y(), y + s * p_cart.x() + c * p_cart.y(), p_cart.z()};
}
/// Cart-frame point of a world point.
inline Eigen::Vector3d worldToCart(double x, double y, double yaw, const Eigen::Vector3d& p_world) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double dx = p_world.x() - x, dy = p_world.y() - y;
  return {c * dx + s * dy, -s * dx + c * dy, p_world.z()};
}

}  // namespace mocart
