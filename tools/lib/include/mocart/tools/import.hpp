// mocart-import's logic: a foreign robot's LCM log (shared/data/MANIFEST.md: the UMich MBot 2017 with OptiTrack, the
// Maebot 2016) turned into a mocart session: ENCODERS, GYRO, GROUND_TRUTH (OptiTrack only), SESSION_INFO, and a
// session file with the robot's nominal geometry. The foreign types are read field by field from their bytes with
// the checks of mocart's own wire check (fingerprint, exact length: never a length the bytes claim), not with
// generated code. Every channel not imported is counted, every message that does not decode is counted with its
// reason; nothing is dropped silently.
//
// Stamps (docs/real_data.md): the robots stamp ENCODERS and IMU with their own clock, 100-300 ms off the log's
// receive time, so a sample's utime is its device time mapped to the log's clock by a PassiveClockMap (the lowest
// receive latency wins); the Maebot's IMU utime is constant (firmware bug), so its samples get the receive time.
// OptiTrack's TRUE_POSE comes from another computer: it is stamped with its receive time (its latency is one LAN
// hop), and its pose is expressed in the robot's start frame (the truth pose when the first encoder message arrived
// is the origin, heading 0), the frame the estimator starts in.
#pragma once

#include "mocart/core/odometry.hpp"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mocart {
class LogReader;
class LogWriter;
}  // namespace mocart

namespace mocart::tools::import {

/// LCM fingerprints of the foreign types (lcm-gen's hash of the .lcm files in shared/data/*/lcmtypes; the Maebot's
/// and pose_xyt_t's are also listed in shared/data/maebot2016/lcmtypes/FINGERPRINTS.txt).
constexpr uint64_t kMbotEncoderHash = 0xa8b04e85ffa9d1d1ULL;     // mbot_encoder_t, 8+8+8+8+2+2 = 36 bytes
constexpr uint64_t kMbotImuHash = 0x5d3f1ec742142382ULL;         // mbot_imu_t, 8+8+13x4 = 68 bytes
constexpr uint64_t kPoseXytHash = 0x1f317af1246276acULL;         // pose_xyt_t, 8+8+3x4 = 28 bytes
constexpr uint64_t kMaebotEncodersHash = 0x7d090bfb221d74f9ULL;  // maebot_encoders_t, 8+8+2x4 = 24 bytes
constexpr uint64_t kMaebotImuHash = 0xed966784146237ecULL;       // maebot_imu_t, 8+8+9x8 = 88 bytes
/// MPU-9150 gyro at +-250 deg/s full scale (the Maebot team's code): 131 LSB per deg/s.
constexpr double kMaebotGyroLsbPerDegps = 131.0;

struct ForeignEncoders {
  int64_t utime = 0;            ///< the robot's clock, us
  int64_t left = 0, right = 0;  ///< cumulative ticks
};
struct ForeignGyro {
  int64_t utime = 0;
  double yaw_rate_radps = 0.0;  ///< about z (up), counter-clockwise positive
};
struct ForeignPose {
  int64_t utime = 0;
  double x_m = 0.0, y_m = 0.0, theta_rad = 0.0;
};

/// The decoders: nullopt (and the reason in why) unless the bytes are exactly one message of the type.
std::optional<ForeignEncoders> decodeMbotEncoders(const std::vector<uint8_t>& b, std::string* why = nullptr);
std::optional<ForeignGyro> decodeMbotImu(const std::vector<uint8_t>& b,
                                         std::string* why = nullptr);  ///< gyro[2], deg/s
std::optional<ForeignPose> decodePoseXyt(const std::vector<uint8_t>& b, std::string* why = nullptr);
std::optional<ForeignEncoders> decodeMaebotEncoders(const std::vector<uint8_t>& b, std::string* why = nullptr);
/// raw_angular_velocity[2] in counts (131 per deg/s).
std::optional<ForeignGyro> decodeMaebotImu(const std::vector<uint8_t>& b, std::string* why = nullptr);

/// A robot the importer knows: its channels and nominal geometry (MANIFEST.md, from the team's code).
struct Robot {
  std::string name;              ///< "mbot2017" | "maebot2016"
  std::string encoders_channel;  ///< MBOT_ENCODERS | MAEBOT_ENCODERS
  std::string imu_channel;       ///< MBOT_IMU | MAEBOT_IMU
  std::string truth_channel;     ///< TRUE_POSE (OptiTrack) or "" (none)
  bool imu_has_clock = true;     ///< false: the IMU's utime is unusable (Maebot), stamp with the receive time
  double nominal_imu_period_s = 0.04;
  WheelGeometry geometry;
  std::string geometry_note;  ///< where the figures come from
  std::string note;           ///< about channels left out on purpose (in the report)
};
const Robot& mbot2017();
const Robot& maebot2016();
/// The robot whose encoder channel the log has; nullptr if none.
const Robot* detectRobot(const std::string& log_path);

struct Stats {
  std::string robot;
  int64_t events = 0;
  std::map<std::string, int64_t> written;      ///< mocart channel -> messages written
  std::map<std::string, int64_t> skipped;      ///< foreign channel not imported -> events
  std::map<std::string, int64_t> undecodable;  ///< imported channel -> messages that did not decode
  std::vector<std::string> reasons;            ///< the first reason per undecodable channel
  int64_t clock_rejected = 0;                  ///< device times the clock map rejected (stamped with receive time)
  int64_t stamps_held = 0;                     ///< stamps moved 1 us later to keep a stream increasing
  int64_t max_latency_us = 0;                  ///< largest receive time - mapped device time
  double truth_length_m = 0.0;                 ///< OptiTrack path length (xy), m
  double truth_turn_deg = 0.0;                 ///< OptiTrack heading change, deg (CCW positive)
  double truth_gap_m = 0.0;                    ///< OptiTrack end minus start, m
  std::string damage;                          ///< the input's damage report
  std::string note;                            ///< Robot::note
};

struct Options {
  std::string scenario;  ///< SESSION_INFO.scenario; "" = robot name + file name
  /// With truth: SESSION_INFO says closed when the OptiTrack end is within this of its start (m).
  double closed_gap_m = 0.10;
};

/// Imports reader's log into writer (which it closes).
Stats run(LogReader& reader, LogWriter& writer, const Robot& robot, const Options& opt);
/// The session file: the robot's `cart:` geometry and `estimator.inputs: [encoders, gyro]` (no mocap).
std::string sessionYaml(const Robot& robot, const std::string& source_log);
/// What was imported, skipped and not decodable (several lines).
std::string report(const Stats& s);

}  // namespace mocart::tools::import
