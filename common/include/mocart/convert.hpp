// The one conversion layer between core's plain structs and the generated LCM types.
#pragma once

#include "mocart/core/estimator.hpp"
#include "mocart/core/samples.hpp"
#include "mocart/core/sim/scenario.hpp"

#include <mocart/cart_pose_t.hpp>
#include <mocart/encoders_t.hpp>
#include <mocart/ground_truth_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/markers_world_t.hpp>
#include <mocart/mocap_frame_t.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mocart {

EncoderSample fromLcm(const encoders_t& m);
GyroSample fromLcm(const gyro_t& m);
MocapFrame fromLcm(const mocap_frame_t& m);
CartPose fromLcm(const cart_pose_t& m);

encoders_t toLcm(const EncoderSample& s);
gyro_t toLcm(const GyroSample& s);
mocap_frame_t toLcm(const MocapFrame& f);
cart_pose_t toLcm(const CartPose& p, int64_t seq);
markers_world_t toLcm(const WorldMarkers& w, int64_t seq);
ground_truth_t toLcm(const sim::TruthSample& t);
marker_t toLcm(const Marker& m);

/// Channel of a method's pose.
const char* poseChannel(Method m);

/// Encode any generated LCM type into its wire bytes.
template <class T>
std::vector<uint8_t> encode(const T& msg) {
  std::vector<uint8_t> buf(static_cast<size_t>(msg.getEncodedSize()));
  msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  return buf;
}
/// Decode wire bytes; nullopt if they are not a valid message of this type (wrong fingerprint, short).
template <class T>
std::optional<T> decode(const void* data, size_t len) {
  T msg;
  if (msg.decode(data, 0, static_cast<int>(len)) < 0) return std::nullopt;
  return msg;
}

}  // namespace mocart
