// Every LCM channel mocart uses, in one table: name, message type, role, publisher. UPPER_SNAKE names without
// regex characters (LCM subscribe() takes a regex). The estimator's input and output channels are those of core's
// registry (mocart/core/registry.hpp); the rest are listed here.
#pragma once

#include "mocart/core/registry.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace mocart::channels {

inline constexpr const char* kEncoders = "ENCODERS";  // mocart.encoders_t, encoder driver
inline constexpr const char* kGyro = "GYRO";          // mocart.gyro_t, gyro driver
// mocart.mocap_points_t, mocap driver; its layouts (mocart.marker_layout_t) on MOCAP_LAYOUT (compact_markers.hpp)
inline constexpr const char* kMocapPoints = "MOCAP_POINTS";
inline constexpr const char* kMocapLayout = "MOCAP_LAYOUT";
inline constexpr const char* kMocap = "MOCAP";  // mocart.mocap_frame_t: the mocap driver's before issue 27 (read)
inline constexpr const char* kCartPoseFoot = "CART_POSE_FOOT";         // mocart.cart_pose_t, estimator
inline constexpr const char* kCartPoseFootRaw = "CART_POSE_FOOT_RAW";  // mocart.cart_pose_t, estimator
inline constexpr const char* kCartPoseOdom = "CART_POSE_ODOM";         // mocart.cart_pose_t, estimator
inline constexpr const char* kCartPoseGyro = "CART_POSE_GYRO";         // mocart.cart_pose_t, estimator
// mocart.markers_world_points_t, estimator; layouts on MARKERS_WORLD_LAYOUT. MARKERS_WORLD (mocart.markers_world_t):
// the estimator's before issue 27 (read)
inline constexpr const char* kMarkersWorldPoints = "MARKERS_WORLD_POINTS";
inline constexpr const char* kMarkersWorldLayout = "MARKERS_WORLD_LAYOUT";
inline constexpr const char* kMarkersWorld = "MARKERS_WORLD";
inline constexpr const char* kEstimatorAck = "ESTIMATOR_ACK";  // mocart.estimator_ack_t, estimator
inline constexpr const char* kGroundTruth = "GROUND_TRUTH";    // mocart.ground_truth_t, simulation
inline constexpr const char* kSessionInfo = "SESSION_INFO";    // mocart.session_info_t, simulation
inline constexpr const char* kCartSession = "CART_SESSION";    // mocart.cart_session_t, mocart-cart
// mocart.status_t, every process on its own channel STATUS_<NAME> (statusChannel); "STATUS" alone in older logs
inline constexpr const char* kStatusPrefix = "STATUS_";
inline constexpr const char* kStatusPattern = "STATUS_<NAME>";       // the channel table's row for them
inline constexpr const char* kStatusLegacy = "STATUS";               // mocart.status_t, every process (older logs)
inline constexpr const char* kClockPing = "CLOCK_PING";              // mocart.clock_ping_t, every process
inline constexpr const char* kClockPong = "CLOCK_PONG";              // mocart.clock_pong_t, mocart-record
inline constexpr const char* kRawGyro = "RAW_GYRO";                  // mocart.raw_bytes_t, gyro driver
inline constexpr const char* kRawEncoders = "RAW_ENCODERS";          // mocart.raw_bytes_t, encoder driver
inline constexpr const char* kRawMocap = "RAW_MOCAP";                // mocart.raw_bytes_t, mocap driver
inline constexpr const char* kLogMetadata = "LOG_METADATA";          // mocart.log_metadata_t, mocart-record
inline constexpr const char* kLogChunk = "LOG_CHUNK";                // mocart.log_chunk_t, every log writer
inline constexpr const char* kLogSource = "LOG_SOURCE";              // mocart.log_source_t, mocart-offline
inline constexpr const char* kRecorderStatus = "RECORDER_STATUS";    // mocart.recorder_status_t, mocart-record
inline constexpr const char* kRecorderSummary = "RECORDER_SUMMARY";  // mocart.recorder_status_t, mocart-record
inline constexpr double kRecorderStatusDefaultS = 1.0;               // RECORDER_STATUS's interval (--status-s), s

// mocart.markers_world_points_t, mocart-offline only (placed with the smoothed poses, docs/fused.md), layouts on
// MARKERS_WORLD_SMOOTHED_LAYOUT; MARKERS_WORLD_SMOOTHED (mocart.markers_world_t) before issue 27 (read)
inline constexpr const char* kMarkersWorldSmoothedPoints = "MARKERS_WORLD_SMOOTHED_POINTS";
inline constexpr const char* kMarkersWorldSmoothedLayout = "MARKERS_WORLD_SMOOTHED_LAYOUT";
inline constexpr const char* kMarkersWorldSmoothed = "MARKERS_WORLD_SMOOTHED";
// mocart.vibration_t: the cameras' shake removed from the frames (docs/vibration_removal.md), live (estimator) and
// two-sided (mocart-offline only)
inline constexpr const char* kVibration = "VIBRATION";
inline constexpr const char* kVibrationSmoothed = "VIBRATION_SMOOTHED";

enum class Role {
  kSensor,    ///< an estimator input (a driver publishes it)
  kEstimate,  ///< an estimator output (the offline tool replaces these)
  kTruth,     ///< the simulation's ground truth and session description
  kHealth,    ///< process health (STATUS_<NAME>) and clock agreement (CLOCK_PING, CLOCK_PONG)
  kRaw,       ///< raw device bytes (raw capture)
  kRecorder,  ///< the recorder's own events
};

struct Info {
  std::string name;
  std::string type;  ///< LCM type, package-qualified ("mocart.encoders_t")
  Role role;
  std::string publisher;  ///< the process that publishes it
  std::string where;      ///< "bus", "log" (written by the recorder only) or "bus + log"
  bool numbered = false;  ///< carries a per-channel sequence number (+1 per message) as the field after utime
  /// A family of channels: name is PREFIX<NAME> (the table's row), each channel is PREFIX followed by [A-Z0-9_]+.
  bool pattern = false;
  // How often it is published (mocart-top's expected rates, lcmtypes/README.md's rate column).
  double hz = 0;          ///< its steady rate, Hz, by default; 0 if it has none
  bool sim_time = false;  ///< hz is of simulated time (a replay at --speed 2 doubles it), else of wall time
  std::string rate_key;   ///< the config key or option that sets hz ("" if none)
  std::string per;        ///< exactly one message per message of this channel ("" if not)
  std::string rate_note;  ///< the rest of what the rate depends on, in words
  bool live = false;      ///< always on a live bus: a live mocart program publishes it at hz or per its source
};

/// Every mocart channel: the registry's inputs, its methods' pose channels, the other estimator outputs, the rest.
/// Rebuilt when a method is added to the registry.
const std::vector<Info>& all();
/// The channel's entry, nullptr if it is not a mocart channel.
const Info* find(std::string_view name);
inline bool isMocart(std::string_view name) { return find(name) != nullptr; }
inline bool hasRole(std::string_view name, Role r) {
  const Info* i = find(name);
  return i && i->role == r;
}
/// A process's STATUS channel: STATUS_ followed by name upper-cased, every character outside [A-Z0-9_] as '_'
/// ("estimator" -> STATUS_ESTIMATOR).
std::string statusChannel(std::string_view name);
/// STATUS_<NAME> (or the legacy shared STATUS): a process's health channel, of type mocart.status_t.
bool isStatusChannel(std::string_view c);
/// The channels the estimator consumes (lockstep playback waits for an acknowledgement of these): the registry's
/// inputs, asked directly (no table lock: it is asked for every event of a log).
inline bool isSensorChannel(std::string_view c) { return inputByChannel(c) != nullptr; }
/// The channels the estimator produces (the offline tool replaces them).
inline bool isEstimatorChannel(std::string_view c) { return hasRole(c, Role::kEstimate); }
/// The recorder's own events (LOG_METADATA, RECORDER_STATUS, RECORDER_SUMMARY).
inline bool isRecorderChannel(std::string_view c) { return hasRole(c, Role::kRecorder); }
/// A regex matching exactly the channels of a role (for LCM subscriptions and tools' channel filters).
std::string regexOf(Role r);

/// The table as lcmtypes/README.md's "## Channels" table (mocart-channels --markdown; a unit test keeps them equal).
std::string markdownTable();
/// The table as JSON, for the Python tools (mocart-top): build/lcmtypes/gen/mocart_channels.json, written by the build
/// (mocart-channels --json FILE). {"channels": [{name, type, role, publisher, where, numbered, pattern, hz, sim_time,
/// rate_key, per, rate_note, live}], "methods": [{name, channel, id, colour [r, g, b], offline_only,
/// straight_paths_only}]} (the registry's methods, in report order).
std::string json();

}  // namespace mocart::channels
