// Plain sample structs that flow into and out of the estimator library. Every struct carries the
// measurement instant in microseconds and a unit on every field; nothing here knows about LCM.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace mocart {

enum class Method : int8_t;  // registry.hpp

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Both wheel counters latched at one instant.
struct EncoderSample {
  int64_t time_us = 0;      ///< measurement instant, us
  int64_t seq = 0;          ///< per-stream sequence number
  int64_t left_count = 0;   ///< cumulative signed ticks, forward positive
  int64_t right_count = 0;  ///< cumulative signed ticks, forward positive
  int32_t flags = 0;        ///< device flags (encoders_t.FLAG_*)
  /// The bits of flags (the same as mocart.encoders_t's FLAG_*; bus/src/convert.cpp checks).
  static constexpr int32_t kFlagLeftFault = 1, kFlagRightFault = 2, kFlagDeviceReset = 4;
  static constexpr int32_t kFlagFaults = kFlagLeftFault | kFlagRightFault;
};

/// One yaw-rate gyro sample.
struct GyroSample {
  int64_t time_us = 0;  ///< end of the integration interval, us
  int64_t seq = 0;
  double yaw_rate_radps = 0.0;    ///< about cart z (up), counter-clockwise positive
  double delta_angle_rad = kNaN;  ///< angle since the previous sample, rad; NaN if rate only
  double dt_s = 0.0;              ///< integration interval, s
  bool valid = true;
  double temperature_c = kNaN;
};

/// One mocap marker; position in the frame of the containing struct.
struct Marker {
  std::string label;
  int32_t id = 0;
  Eigen::Vector3d p_m = Eigen::Vector3d::Constant(kNaN);  ///< m
  bool visible = false;
  double residual_m = kNaN;
};

/// A marker's name: its label, or "M<id>" for an unlabelled one.
inline std::string markerLabel(const Marker& m) { return m.label.empty() ? "M" + std::to_string(m.id) : m.label; }

/// One mocap frame, markers in the cart frame (x forward, y left, z up, origin on the floor).
struct MocapFrame {
  int64_t time_us = 0;
  int64_t seq = 0;
  int64_t frame_number = 0;
  std::vector<Marker> markers;
  /// The compact layout (marker_layout_t.layout_id: a hash of the count, labels and ids) these markers' labels and ids
  /// are of, as the frame was decoded; 0 if not known. Code that changes a label or an id, or the markers' count,
  /// sets it to 0. Readers use it to skip comparing labels frame by frame.
  int64_t layout_id = 0;
};

/// The cart's planar pose in the world frame (the cart's pose at the session start).
struct CartPose {
  int64_t time_us = 0;
  Method method{};  ///< the registry id of the method that made it
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;  ///< unwrapped
  double forward_speed_mps = 0.0;
  double yaw_rate_radps = 0.0;
  std::array<double, 9> covariance{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};  ///< (x, y, yaw) row-major
  double distance_m = 0.0;   ///< signed distance along the path
  int32_t stale_inputs = 0;  ///< InputInfo::stale_bit of each stale input (registry.hpp)
  bool valid = false;
};

}  // namespace mocart
