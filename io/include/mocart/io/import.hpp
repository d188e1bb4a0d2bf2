// mocart-import's logic: a log recorded outside mocart turned into a mocart session (docs/real_data.md, "What
// mocart-import reads"): a foreign robot's LCM log (shared/data/MANIFEST.md: the UMich MBot 2017 with OptiTrack, the
// Maebot 2016): ENCODERS, GYRO, GROUND_TRUTH (OptiTrack only), SESSION_INFO, and a session file with the robot's
// nominal geometry; a ROS 1 bag (below: the Husky's odometry as a virtual encoder, IMU, GPS); a C3D or TRC marker file
// as MOCAP frames (below); any other LCM log is listed (listUnknownLog) and refused. The foreign LCM types are read
// field by field from their bytes with the checks of mocart's own wire check (fingerprint, exact length: never a
// length the bytes claim), not with generated code. Every channel not imported is counted, every message that does
// not decode is counted with its reason; nothing is dropped silently.
//
// Stamps (docs/real_data.md): the robots stamp ENCODERS and IMU with their own clock, 100-300 ms off the log's
// receive time, so a sample's utime is its device time mapped to the log's clock by a PassiveClockMap (the lowest
// receive latency wins); the Maebot's IMU utime is constant (firmware bug), so its samples get the receive time.
// OptiTrack's TRUE_POSE comes from another computer: it is stamped with its receive time (its latency is one LAN
// hop), and its pose is expressed in the robot's start frame (the truth pose when the first encoder message arrived
// is the origin, heading 0), the frame the estimator starts in.
#pragma once

#include "mocart/core/odometry.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mocart::drivers {
struct MarkerFile;
}  // namespace mocart::drivers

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

/// A log the importer knows nothing of: every channel with its count and its messages' LCM fingerprint (the first 8
/// bytes; "mixed" when they differ), sorted by name, for the refusal message.
std::string listUnknownLog(const std::string& log_path);

// ---- ROS 1 bags (import_bag.cpp; docs/real_data.md "The Husky bag") -------------------------------------------
// The bag is read by tools/lib/python/mocart_rosbag_dump.py (the rosbags library, in .venv), which prints the topics
// wanted as text lines; the conversion below turns those lines into a mocart session.

/// True when the file starts with a ROS 1 bag's magic "#ROSBAG V2.0".
bool isRosBag(const std::string& path);

struct BagOptions {
  std::string imu_topic = "/imu/data";                         ///< sensor_msgs/Imu
  std::string odom_topic = "/husky_velocity_controller/odom";  ///< nav_msgs/Odometry (integrated wheel odometry)
  std::string fix_topic = "/fix";                              ///< sensor_msgs/NavSatFix (the reference)
  int imu_yaw_axis = 1;       ///< angular_velocity component that is the yaw rate: 0 x, 1 y (the Husky's), 2 z
  double imu_yaw_sign = 1.0;  ///< +1: that component is counter-clockwise positive about up
  std::string scenario;       ///< SESSION_INFO.scenario; "" = "rosbag/" + file name
  /// The virtual encoder that carries the odometry's increments: 0.1 mm per count (a wheel of 1 m circumference,
  /// 10000 counts per revolution) and a track of 1 m. Any values would do: the estimator uses the same ones.
  WheelGeometry virtual_wheels{1.0 / 3.14159265358979323846, 1.0 / 3.14159265358979323846, 10000.0, 1.0};
  double gps_path_step_s = 2.0;  ///< GPS path length (distance_m) summed over fixes this far apart (noise), s
  /// Import only messages whose header.stamp is at least this long after the bag's first receive time, s: to start
  /// at a standstill (the gyro method measures its bias at the start: the Husky stands still from 236.6 to 246.2 s).
  double from_s = 0.0;
};

struct BagStats {
  std::map<std::string, std::pair<std::string, int64_t>> topics;  ///< every topic: type, messages
  std::map<std::string, int64_t> written;                         ///< mocart channel -> messages
  std::map<std::string, int64_t> undecodable;                     ///< topic -> messages rosbags could not read
  int64_t no_fix = 0;             ///< NavSatFix with status -1 (no fix): not a reference point
  int64_t before_from = 0;        ///< messages before BagOptions::from_s: left out
  int64_t stamps_held = 0;        ///< header stamps moved 1 us later to keep a stream increasing
  double odom_path_m = 0;         ///< the odometry's path length (sum of |position increments|), m
  double odom_turn_deg = 0;       ///< the odometry's heading change, deg (CCW positive)
  double odom_lateral_max_m = 0;  ///< largest sideways step of the odometry (0 for a skid-steer model), m
  double odom_backward_m = 0;     ///< distance the odometry moved backwards (negative forward steps), m
  double gyro_turn_deg = 0;       ///< the yaw rate as imported, integrated over the bag (bias included), deg
  double gps_path_m = 0;          ///< GPS path length at gps_path_step_s, m
  double gps_path_all_m = 0;      ///< GPS path length fix to fix (inflated by its noise), m
  double gps_gap_m = 0;           ///< GPS end minus the start point, m
  double stamp_lag_median_ms[3] = {0, 0, 0};  ///< receive - header.stamp, imu / odom / fix, ms
  bool complete = false;                      ///< the dump ended with its D line
};

/// Reads the dump's lines (mocart_rosbag_dump.py) and writes the session (ENCODERS from the odometry, GYRO, the GPS
/// as GROUND_TRUTH with yaw NaN, SESSION_INFO at the start and the end) into writer, which it closes. Throws
/// InputError when a wanted topic is missing or a line is malformed (with its line number).
BagStats importBagDump(std::istream& dump, LogWriter& writer, const BagOptions& opt, const std::string& source);
/// Runs `python script bag --imu T --odom T --fix T` and returns its standard output (the dump). Throws InputError
/// with the script's exit status when it fails (its stderr passes through: the reason, e.g. rosbags not installed).
std::string dumpBag(const std::string& python, const std::string& script, const std::string& bag,
                    const BagOptions& opt);
/// The session file: the virtual wheels in `cart:`, `estimator.inputs: [encoders, gyro]`.
std::string bagSessionYaml(const BagOptions& opt, const std::string& source);
std::string bagReport(const BagStats& s, const BagOptions& opt);
// ---- Marker files as MOCAP sessions (import_markers.cpp; docs/real_data.md "Marker files") ---------------------

/// Frame 0 of a marker file (which carries no date) is written at this utime (2017-07-14), us.
constexpr int64_t kMarkerFileStartUtime = 1500000000000000LL;

struct MarkerImportOptions {
  std::string up = "auto";       ///< the file's up axis: x|y|z|-x|-y|-z; auto: z (C3D), y (TRC: OpenSim's Y up)
  std::string forward = "auto";  ///< the cart's x: an axis, or "walk" (the feet's overall motion, horizontal);
                                 ///< auto: walk (C3D: overground walks), x (TRC: OpenSim's X = direction of travel)
  std::vector<std::string> left, right;  ///< foot markers (heel first); empty: a known set found in the file
  double stance_margin_m = -1;           ///< stance height = lowest foot marker + this; < 0: 0.015 (C3D), 0.05 (TRC)
  bool still = false;                    ///< the cart stood still: GROUND_TRUTH at rest (0, 0, 0) at every frame
  std::string scenario;                  ///< SESSION_INFO.scenario; "" = "markers/" + file name
};

struct MarkerImportStats {
  std::string format;  ///< c3d | trc
  double rate_hz = 0;
  std::string units;
  int64_t frames = 0, markers = 0, visible = 0, occluded = 0;
  std::vector<std::string> left, right;  ///< the foot markers used
  std::string feet_source;               ///< "--left/--right" or the known set's name
  double stance_max_height_m = 0;
  double walk_yaw_deg = 0;  ///< the rotation about up applied for forward = walk, deg
  Eigen::Matrix3d to_cart = Eigen::Matrix3d::Identity();
  std::map<std::string, int64_t> written;
  int64_t events = 0;  ///< gait events in the file (not imported: listed)
};

/// The rotation from the file's axes to the cart frame (x forward, z up) for up and forward axis names ("walk" and
/// "auto" are resolved before). Throws ConfigError for an unknown name or parallel axes.
Eigen::Matrix3d axesToCart(const std::string& up, const std::string& forward);
/// Imports a marker file (already read: drivers::readC3d / readTrc) into writer (closed). format: c3d | trc.
MarkerImportStats importMarkers(const drivers::MarkerFile& f, const std::string& format, LogWriter& writer,
                                const MarkerImportOptions& opt, const std::string& source);
/// The session file: inputs [mocap], the foot markers and stance height (estimator.foot).
std::string markerSessionYaml(const MarkerImportStats& s, const std::string& source);
std::string markerReport(const MarkerImportStats& s);

// ---- The whole import (mocart-import; import_file.cpp) ---------------------------------------------------------

/// What mocart-import is asked for.
struct FileImport {
  std::string in;       ///< the foreign file
  std::string out;      ///< the mocart session log to write
  std::string session;  ///< the session file (YAML) to write; "" = none
  Options lcm;          ///< its scenario serves every kind of input
  BagOptions bag;
  MarkerImportOptions markers;
  std::string python, rosbag_dump;  ///< bags: the Python with the rosbags library, mocart_rosbag_dump.py
};
/// Imports the file by its kind: a ROS 1 bag (its magic), a marker file (.c3d, .trc), else a known robot's LCM log.
/// Returns what was imported (report, bagReport or markerReport). InputError for a file that cannot be opened or
/// that no importer knows (its channels listed: listUnknownLog).
std::string importFile(const FileImport& req);

/// WGS84 latitude/longitude (deg) to east/north (m) in the plane tangent at (lat0, lon0) (exact enough over km).
void toEastNorth(double lat_deg, double lon_deg, double lat0_deg, double lon0_deg, double* east_m, double* north_m);

}  // namespace mocart::tools::import
