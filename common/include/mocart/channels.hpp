// Every LCM channel name, defined once. UPPER_SNAKE, no regex characters (LCM subscribe() takes a regex).
#pragma once

namespace mocart::channels {

inline constexpr const char* kEncoders = "ENCODERS";                   // mocart.encoders_t, encoder driver
inline constexpr const char* kGyro = "GYRO";                           // mocart.gyro_t, gyro driver
inline constexpr const char* kMocap = "MOCAP";                         // mocart.mocap_frame_t, mocap driver
inline constexpr const char* kCartPoseFoot = "CART_POSE_FOOT";         // mocart.cart_pose_t, estimator
inline constexpr const char* kCartPoseFootRaw = "CART_POSE_FOOT_RAW";  // mocart.cart_pose_t, estimator
inline constexpr const char* kCartPoseOdom = "CART_POSE_ODOM";         // mocart.cart_pose_t, estimator
inline constexpr const char* kCartPoseGyro = "CART_POSE_GYRO";         // mocart.cart_pose_t, estimator
inline constexpr const char* kMarkersWorld = "MARKERS_WORLD";          // mocart.markers_world_t, estimator
inline constexpr const char* kEstimatorAck = "ESTIMATOR_ACK";          // mocart.estimator_ack_t, estimator
inline constexpr const char* kGroundTruth = "GROUND_TRUTH";  // mocart.ground_truth_t, simulation (mocap driver)
inline constexpr const char* kSessionInfo = "SESSION_INFO";  // mocart.session_info_t, simulation (mocap driver)
inline constexpr const char* kStatus = "STATUS";             // mocart.status_t, every process
inline constexpr const char* kRawGyro = "RAW_GYRO";          // mocart.raw_bytes_t, gyro driver (raw capture)
inline constexpr const char* kRawEncoders = "RAW_ENCODERS";  // mocart.raw_bytes_t, encoder driver (raw capture)
inline constexpr const char* kRawMocap = "RAW_MOCAP";        // mocart.raw_bytes_t, mocap driver (raw capture)
inline constexpr const char* kLogMetadata = "LOG_METADATA";  // mocart.log_metadata_t, mocart-record (in the log only)
inline constexpr const char* kRecorderStatus =
    "RECORDER_STATUS";  // mocart.recorder_status_t, mocart-record (log + bus)
inline constexpr const char* kRecorderSummary =
    "RECORDER_SUMMARY";  // mocart.recorder_status_t, mocart-record (log only)

/// The channels the estimator consumes (lockstep playback waits for an acknowledgement of these).
inline bool isSensorChannel(const char* c);
/// The channels the estimator produces (the offline tool replaces them).
inline bool isEstimatorChannel(const char* c);
/// The recorder's own events (LOG_METADATA, RECORDER_STATUS, RECORDER_SUMMARY).
inline bool isRecorderChannel(const char* c);

}  // namespace mocart::channels

#include <cstring>

namespace mocart::channels {
inline bool isSensorChannel(const char* c) {
  return !std::strcmp(c, kEncoders) || !std::strcmp(c, kGyro) || !std::strcmp(c, kMocap);
}
inline bool isEstimatorChannel(const char* c) {
  return !std::strcmp(c, kCartPoseFoot) || !std::strcmp(c, kCartPoseFootRaw) || !std::strcmp(c, kCartPoseOdom) ||
         !std::strcmp(c, kCartPoseGyro) || !std::strcmp(c, kMarkersWorld) || !std::strcmp(c, kEstimatorAck);
}
inline bool isRecorderChannel(const char* c) {
  return !std::strcmp(c, kLogMetadata) || !std::strcmp(c, kRecorderStatus) || !std::strcmp(c, kRecorderSummary);
}
}  // namespace mocart::channels
