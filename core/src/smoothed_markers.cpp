#include "mocart/core/smoothed_markers.hpp"

#include "mocart/core/geometry.hpp"

#include <algorithm>

namespace mocart {

std::optional<CartPose> interpolatePose(const std::vector<CartPose>& poses, int64_t t_us) {
  const auto later =
      std::lower_bound(poses.begin(), poses.end(), t_us, [](const CartPose& p, int64_t t) { return p.time_us < t; });
  if (later == poses.end()) return std::nullopt;
  if (later->time_us == t_us) return later->valid ? std::optional<CartPose>(*later) : std::nullopt;
  if (later == poses.begin()) return std::nullopt;
  const CartPose& a = *(later - 1);
  const CartPose& b = *later;
  if (!a.valid || !b.valid) return std::nullopt;
  const double w = static_cast<double>(t_us - a.time_us) / static_cast<double>(b.time_us - a.time_us);
  CartPose p = a;
  p.time_us = t_us;
  p.x_m = a.x_m + w * (b.x_m - a.x_m);
  p.y_m = a.y_m + w * (b.y_m - a.y_m);
  p.yaw_rad = a.yaw_rad + w * (b.yaw_rad - a.yaw_rad);  // unwrapped: a plain difference
  p.distance_m = a.distance_m + w * (b.distance_m - a.distance_m);
  return p;
}

WorldMarkers placeMarkers(const MocapFrame& f, const CartPose& cart, double max_marker_range_m) {
  WorldMarkers wm;
  placeMarkers(f, cart, max_marker_range_m, wm);
  return wm;
}

void placeMarkers(const MocapFrame& f, const CartPose& cart, double max_marker_range_m, WorldMarkers& wm) {
  wm.time_us = f.time_us;
  wm.frame_number = f.frame_number;
  wm.layout_id = f.layout_id;
  wm.method = cart.method;
  wm.cart = cart;
  wm.markers.resize(f.markers.size());
  const CartToWorld to_world(cart.x_m, cart.y_m, cart.yaw_rad);
  for (size_t i = 0; i < f.markers.size(); ++i) {
    const Marker& m = f.markers[i];
    Marker& w = wm.markers[i];
    w = m;  // copy-assignment keeps the label's capacity
    if (m.visible && m.p_m.allFinite() && m.p_m.norm() <= max_marker_range_m) {
      w.p_m = to_world(m.p_m);
    } else {
      w.visible = false;
      w.p_m = Eigen::Vector3d::Constant(kNaN);
    }
  }
}

}  // namespace mocart
