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

/// The map from the cart frame to the world of a planar pose (x, y, yaw; z passes through), with the yaw's cosine
/// and sine taken once: for placing many points with one pose (a frame's markers).
struct CartToWorld {
  double x, y, c, s;
  CartToWorld(double x_m, double y_m, double yaw) : x(x_m), y(y_m), c(std::cos(yaw)), s(std::sin(yaw)) {}
  Eigen::Vector3d operator()(const Eigen::Vector3d& p_cart) const {
    return {x + c * p_cart.x() - s * p_cart.y(), y + s * p_cart.x() + c * p_cart.y(), p_cart.z()};
  }
};
/// World point of a point given in the cart frame (planar pose x, y, yaw; z passes through).
inline Eigen::Vector3d cartToWorld(double x, double y, double yaw, const Eigen::Vector3d& p_cart) {
  return CartToWorld(x, y, yaw)(p_cart);
}
/// Cart-frame point of a world point.
inline Eigen::Vector3d worldToCart(double x, double y, double yaw, const Eigen::Vector3d& p_world) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double dx = p_world.x() - x, dy = p_world.y() - y;
  return {c * dx + s * dy, -s * dx + c * dy, p_world.z()};
}

}  // namespace mocart
