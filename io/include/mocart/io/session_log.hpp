// The one reader of a mocart session log into memory: every tool that needs a whole session (mocart-export,
// mocart-eval, mocart-calibrate, the gait report) reads it here, once. Every message passes the wire-layout check
// (convert.hpp decode<T>) before it is decoded; a message that does not decode is counted per channel and skipped;
// every channel that is not mocart's is counted and skipped; the log reader's damage report is kept.
//
// What is read (ReadOptions chooses the heavy parts):
//   SESSION_INFO                    the last one (the simulation repeats it every second)
//   CART_POSE_*                     every method's poses, by Method, in log order
//   GROUND_TRUTH                    poses, stance and (truth_markers) the exact world-frame markers
//   MARKERS_WORLD(_SMOOTHED)        (markers) every frame, labels kept, in log order
//   MOCAP                           (mocap) every frame, cart frame, labels kept
//   ENCODERS, GYRO                  (inputs) the samples
// Other mocart channels (STATUS_*, CLOCK_*, the recorder's) are only counted.
#pragma once

#include "mocart/core/estimator.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/core/samples.hpp"
#include "mocart/logio.hpp"
#include "mocart/sim/scenario.hpp"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mocart::tools::session_log {

/// SESSION_INFO (session_info_t).
struct SessionInfo {
  int64_t utime = 0;
  std::string scenario;
  int64_t seed = -1;
  std::string path_kind;  ///< straight | rectangle | file
  int direction = 0;      ///< +1 CW, -1 CCW, 0 open
  double path_length_m = 0.0;
  bool closed = false;
  double speed_factor = 1.0;
  int64_t start_utime = 0;  ///< the world frame's instant, us since the epoch
};

struct ReadOptions {
  bool markers = true;        ///< MARKERS_WORLD and MARKERS_WORLD_SMOOTHED frames
  bool mocap = true;          ///< MOCAP frames
  bool truth_markers = true;  ///< GROUND_TRUTH's exact world markers (its poses and stance are always kept)
  bool inputs = false;        ///< ENCODERS and GYRO samples
};

struct SessionLog {
  std::string path;
  std::optional<SessionInfo> info;                   ///< the last SESSION_INFO; nullopt if the log has none
  std::map<Method, std::vector<CartPose>> poses;     ///< CART_POSE_* by method (from the message's method field)
  std::vector<sim::TruthSample> truth;               ///< GROUND_TRUTH (stance: ground_truth_t.STANCE_*)
  std::vector<WorldMarkers> markers_world;           ///< MARKERS_WORLD
  std::vector<WorldMarkers> markers_world_smoothed;  ///< MARKERS_WORLD_SMOOTHED (mocart-offline's)
  std::vector<MocapFrame> mocap;                     ///< MOCAP, cart frame
  std::vector<EncoderSample> encoders;
  std::vector<GyroSample> gyro;

  std::map<std::string, int64_t> channel_counts;    ///< events per channel, every channel
  std::map<std::string, int64_t> unknown_channels;  ///< channels that are not mocart's: skipped, counted
  std::map<std::string, int64_t> undecodable;       ///< per channel: messages that failed the wire check, skipped
  std::map<std::string, std::string> first_undecodable_why;  ///< per channel: why the first one failed
  int64_t events = 0;
  int64_t first_timestamp_us = 0, last_timestamp_us = 0;  ///< the logger's receive stamps, first and last event
  LogReadStats read_stats;
  std::string damage;  ///< the log reader's damage report ("" if none)

  int64_t undecodableTotal() const;
  int64_t unknownTotal() const;
};

/// Reads the whole log. Throws mocart::InputError (exit code 3) if it cannot be opened.
SessionLog read(const std::string& path, const ReadOptions& opt = {});

/// A one-paragraph account of what was skipped: unknown channels, undecodable messages (with the first reason),
/// damage. "" when nothing was.
std::string skippedReport(const SessionLog& s);

/// SESSION_INFO's account of the path into a session of a tool (the calibration's, the evaluation's: any struct with
/// these fields).
template <class Session>
void copyPath(const SessionInfo& info, Session& s) {
  s.scenario = info.scenario;
  s.path_kind = info.path_kind;
  s.direction = info.direction;
  s.closed = info.closed;
  s.path_length_m = info.path_length_m;
}

/// Every marker label of the frames in order of first appearance ("" labels become "M<id>").
std::vector<std::string> markerLabels(const std::vector<WorldMarkers>& frames);
/// The label a marker is known by: its label, or "M<id>" when it has none.
std::string labelOf(const Marker& m);

}  // namespace mocart::tools::session_log
