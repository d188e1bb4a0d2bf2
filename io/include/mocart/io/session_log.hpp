// The one reader of a mocart session log into memory: every tool that needs a whole session (mocart-export,
// mocart-eval, mocart-calibrate, the gait report) reads it here, once. Every message passes the wire-layout check
// (convert.hpp decode<T>) before it is decoded; a message that does not decode is counted per channel and skipped;
// every channel that is not mocart's is counted and skipped; the log reader's damage report is kept. A decoded
// message of a numbered channel is kept only if its values are plausible (finite, positions within
// kMaxAbsPosition, a pose of its channel's method) and it is in its channel's consistent chain (io/stream_chain.hpp:
// seq, stamp and the channel's own counters: frame numbers, wheel counts, positions); the rest is junk, counted per
// channel and reason with its first and last time (`skipped`), and no figure sees it.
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
#include "mocart/io/stream_chain.hpp"
#include "mocart/logio.hpp"
#include "mocart/sim/scenario.hpp"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mocart::tools::session_log {

/// A position further than this from the world's origin (m) is not a measurement (a field set to 1e300).
inline constexpr double kMaxAbsPosition = 1e6;
/// A rate (rad/s) above this is not a yaw gyro's.
inline constexpr double kMaxAbsRate = 1e3;

/// The reasons a message of a mocart channel is skipped (SessionLog::skipped's keys).
inline constexpr const char* kUndecodable = "do not decode";
inline constexpr const char* kBadValues = "values";  ///< non-finite or absurd values, or another method's pose
/// A compact marker frame whose layout never came (compact_markers.hpp): counted when skipped, and at the end for
/// those still held.
inline constexpr const char* kNoLayout = "no layout";
/// The chain's reasons (io::Junk) by name: "seq", "stamp", and the channel's counters ("frame number", "wheel
/// counts", "position").
std::string junkReason(const std::string& channel, io::Junk j);

/// The chain of a numbered channel as every log tool sees it (loginfo's and offline's too): seq and stamps, plus the
/// counters of the channel's type when the reader decodes them (counters = true).
io::ChainConfig chainConfig(const std::string& channel, bool counters);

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
  std::string source;               ///< the input log read with it (mocart-offline's LOG_SOURCE), "" if none
  std::optional<SessionInfo> info;  ///< the last SESSION_INFO; nullopt if the log has none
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
  /// per channel and reason (kUndecodable, kBadValues, junkReason): messages skipped, first and last receive time
  std::map<std::string, std::map<std::string, io::Tally>> skipped;
  std::map<std::string, io::ChainStats> chains;  ///< per numbered channel read: its chain (gaps, new numberings)
  int64_t events = 0;
  int64_t first_timestamp_us = 0, last_timestamp_us = 0;  ///< the logger's receive stamps, first and last event
  LogReadStats read_stats;
  std::string damage;  ///< the log reader's damage report ("" if none)

  int64_t undecodableTotal() const;
  int64_t unknownTotal() const;
  /// Messages of mocart channels skipped as implausible (values, seq, stamps, counters; not the undecodable ones).
  int64_t implausibleTotal() const;
};

/// Reads the whole log, with the input it was computed from when it names one (io/session_reader.hpp). Throws
/// mocart::InputError (exit code 3) if it cannot be opened, or names an input that is missing or changed.
SessionLog read(const std::string& path, const ReadOptions& opt = {});

/// A one-paragraph account of what was skipped: unknown channels, undecodable messages (with the first reason),
/// implausible messages per channel by reason, each with its first and last time, damage. "" when nothing was.
std::string skippedReport(const SessionLog& s);
/// "first at 0.52 s, last at 24.98 s" (receive times, s after t0_us): when a tally's messages came.
std::string when(const io::Tally& t, int64_t t0_us);
/// "N implausible messages (seq n, stamp n, ...; first at .., last at ..)" of one channel's reasons (kUndecodable
/// left out unless undecodable_too: then "N messages (do not decode n, seq n, ...)"); "" if none.
std::string describeJunk(const std::map<std::string, io::Tally>& by_reason, int64_t t0_us,
                         bool undecodable_too = false);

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
