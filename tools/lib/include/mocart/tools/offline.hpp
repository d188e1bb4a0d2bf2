// mocart-offline's logic: the estimator (EstimatorNode) over a log, no bus, no clock: sensor messages go through the
// estimator, whose outputs are written with the receive time of the input that produced them. The output holds what
// was computed, after a LOG_SOURCE event naming the input (readers of the session merge the two:
// io/session_reader.hpp); with_inputs copies every input event into it instead, the estimator's channels already in
// the input replaced (unless kept).
#pragma once

#include "mocart/core/estimator.hpp"
#include "mocart/io/stream_chain.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mocart {
class LogReader;
class LogWriter;
}  // namespace mocart

namespace mocart::tools::offline {

struct Options {
  /// Copy the input into the output (the output is then the whole session on its own); without it the output
  /// starts with LOG_SOURCE, the input's path relative to the output's folder.
  bool with_inputs = false;
  bool keep_estimator_channels = false;   ///< keep CART_POSE_*/MARKERS_WORLD/ESTIMATOR_ACK found in the input
  std::string writer = "mocart-offline";  ///< LOG_SOURCE's writer (the program and its version)
  bool smooth = true;  ///< at the end, add every method's whole-session (smoothed) poses (EstimatorNode::finish)
  /// Threads for the work that can be split without changing a byte of the output: each pass's reading and decoding
  /// beside the estimating (placing, encoding) and writing, and the methods' smoothers side by side. 1: all on the
  /// caller's.
  int threads = 1;
  /// Called after the first event and then about every MiB read, with the bytes read so far and the bytes to read in
  /// all (the input once, twice with smooth: the second pass places the mocap frames again), and once at the end
  /// with both equal; for a progress line (mocart/progress.hpp).
  std::function<void(int64_t done_bytes, int64_t total_bytes)> on_progress;
};

struct Stats {
  int64_t events = 0;                       ///< events read
  int64_t handled = 0;                      ///< sensor messages the estimator took
  int64_t published = 0;                    ///< estimator outputs written
  int64_t decode_errors = 0;                ///< sensor messages that could not be decoded (skipped)
  std::map<std::string, int64_t> replaced;  ///< estimator channels of the input dropped, per channel
  std::map<std::string, int64_t> other;     ///< channels that are not estimator inputs (copied with_inputs)
  bool inputs_copied = false;               ///< with_inputs: the input's events are in the output
  std::vector<std::pair<std::string, int64_t>> counters;  ///< the estimator's counters at the end
  std::string damage;                                     ///< the input's damage report
  int64_t first_us = 0;  ///< the input's first event (the report's times are seconds after it)
  /// Per estimator input channel: messages that did not decode (skipped), with their first and last receive time.
  std::map<std::string, io::Tally> undecodable;
  /// Per estimator input channel: its consistent chain (io/stream_chain.hpp, seq and stamps: loginfo's), i.e. the
  /// messages with implausible seq/stamps. The estimator's input gate judges them on its own (quarantined_*); the
  /// second pass places only the chain's MOCAP frames.
  std::map<std::string, io::ChainStats> chains;
  int64_t smoothed_frames_skipped = 0;   ///< MOCAP frames the second pass left out as junk
  int64_t smoothed_markers = 0;          ///< MARKERS_WORLD_SMOOTHED_POINTS messages written
  int64_t smoothed_layouts = 0;          ///< MARKERS_WORLD_SMOOTHED_LAYOUT messages written
  int64_t smoothed_vibration = 0;        ///< VIBRATION_SMOOTHED messages written
  std::string smoothed_markers_skipped;  ///< why none were written ("" if they were)
  /// Whether and why each closed-path method (gyro_closed, fused_closed) corrected the session, one line each
  /// (docs/closed_path.md); empty without smoothing.
  std::vector<std::string> closed_path;
};

/// The log's first SESSION_INFO's `closed`, looked for in its first 10 s of log time (the simulation publishes it at
/// the start); nullopt if there is none there.
std::optional<bool> sessionSaysClosed(const std::string& log_path);
/// The lines of Stats::closed_path from the estimator's counters after finish (closedPathOutcomeFromCounters).
std::vector<std::string> closedPathLines(const ClosedPathConfig& c, const NamedCounters& counters);

/// The method whose poses are the whole-session (smoothed) variant of m: the registry row named "<m>_smoothed";
/// nullptr if there is none.
const MethodInfo* smoothedVariant(Method m);
/// mocart-offline's second pass: every mocap frame of the log at log_path placed in the world with the smoothed
/// variant of cfg.markers_method (from finished, EstimatorNode::finish's poses), written on MARKERS_WORLD_SMOOTHED
/// at timestamp_us. Returns the number written; 0 with note set when there is no smoothed variant or no pose.
/// With vibration references configured (estimator.vibration, fiducials), a pass before it estimates the cameras'
/// shake two-sided over the whole session and each frame is placed with it removed (if estimator.vibration.enabled);
/// every frame with a reference in view also gets a VIBRATION_SMOOTHED message (their number in *vibration_written).
/// on_read gets the bytes read over all passes. mocap_good, if given: of the log's MOCAP messages that decode, in log
/// order, those to place (the MOCAP chain's verdicts); the others are left out and counted in *frames_skipped.
/// The frames go on MARKERS_WORLD_SMOOTHED_POINTS after their layout on MARKERS_WORLD_SMOOTHED_LAYOUT when one is due
/// (their number in *layouts_written).
int64_t writeSmoothedMarkers(const std::string& log_path, const std::vector<CartPose>& finished,
                             const EstimatorConfig& cfg, LogWriter& writer, int64_t timestamp_us, std::string& note,
                             const std::function<void(int64_t bytes_read)>& on_read = {},
                             int64_t* vibration_written = nullptr, const std::vector<bool>* mocap_good = nullptr,
                             int64_t* frames_skipped = nullptr, int64_t* layouts_written = nullptr, int threads = 1);

/// Runs the estimator over reader's events into writer (which it closes). With opt.smooth, after the whole-session
/// poses, a second pass over the log at reader.path() writes MARKERS_WORLD_SMOOTHED (writeSmoothedMarkers).
Stats run(LogReader& reader, LogWriter& writer, const EstimatorConfig& cfg, const Options& opt);
/// Stats on stderr (spdlog): throughput, what was replaced, passed through and skipped, the counters.
void report(const Stats& s, const std::string& in, const std::string& out, double seconds);

}  // namespace mocart::tools::offline
