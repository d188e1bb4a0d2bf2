// mocart-export's logic: a session log (best: mocart-offline's smoothed output) out as the files gait labs and
// robotics tools read:
//   markers.c3d   every marker in the world frame (Z up), mm, one C3D frame per mocap frame number at the mocap rate,
//                 a lost frame or an occluded marker as C3D's missing value (residual -1); gait events in the EVENT
//                 group (LABELS "Foot Strike"/"Foot Off", CONTEXTS "Left"/"Right", TIMES (minutes, seconds) from
//                 the first frame), as Vicon Nexus and Qualisys write them
//   markers.trc   the same markers in OpenSim's text format (PathFileType 4, tab separated, mm, missing = empty
//                 fields), Z up or OpenSim's Y up (X forward, Y up, Z = -world y: right-handed)
//   events.csv    the gait events (time, frame, foot, kind)
//   <method>.tum / <method>.csv, ground_truth.tum / .csv   every trajectory (TUM: `t x y z qx qy qz qw`, s and m,
//                 yaw as a rotation about z, valid poses only; CSV: every field, invalid poses kept and flagged)
// The logic is here (unit-tested); tools/src/export.cpp only parses options.
#pragma once

#include "mocart/core/estimator.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/io/session_log.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace mocart::tools::exporter {

enum class Format { kC3d, kTrc, kCsv, kTum };
enum class MarkerSource { kAuto, kSmoothed, kLive };
enum class Up { kZ, kY };

/// "c3d,trc,csv,tum" (any subset, any order) -> formats; ConfigError naming --formats on anything else.
std::vector<Format> parseFormats(const std::string& list);
MarkerSource parseMarkerSource(const std::string& s);  ///< smoothed | live | auto; ConfigError otherwise
Up parseUp(const std::string& s);                      ///< z | y; ConfigError otherwise

/// One gait event as the C3D EVENT group holds it.
/// Events per C3D EVENT group: a parameter's dimension is one byte (more go to EVENT2, EVENT3, ...).
constexpr size_t kC3dMaxEvents = 255;

struct Event {
  double time_s = 0.0;  ///< from the first C3D frame (frame k is at k / rate)
  std::string label;    ///< "Foot Strike" | "Foot Off"
  std::string context;  ///< "Left" | "Right"
};

/// Every marker on one time grid: a row per mocap frame number from the first to the last, a column per label.
struct MarkerTable {
  std::string channel;  ///< MARKERS_WORLD_SMOOTHED or MARKERS_WORLD
  Method method{};      ///< the method whose poses placed them
  std::vector<std::string> labels;
  double rate_hz = 0.0;           ///< the mocap rate (the measured rate, snapped to a whole Hz within 0.1 %)
  double measured_rate_hz = 0.0;  ///< frame numbers over time, first to last frame
  int64_t first_frame_number = 0;
  int64_t first_utime = 0;                      ///< time of the first frame, us since the epoch
  std::vector<int64_t> utime;                   ///< per row: the frame's time (of a lost frame: from the rate)
  std::vector<bool> present;                    ///< per row: the frame is in the log
  std::vector<std::vector<Eigen::Vector3d>> p;  ///< [row][label], world frame, m; NaN when missing
  std::vector<std::vector<double>> residual;    ///< [row][label], m; NaN unknown (present markers)
  int64_t lost_frames = 0;                      ///< frame numbers between the first and last with no frame in the log
  int64_t missing_samples = 0;                  ///< (row, label) cells without a position, lost frames included
  int64_t occluded_samples = 0;  ///< of those, markers in a present frame not visible (or absent from it)
  int64_t out_of_order = 0;      ///< frames whose number was not above the previous one: skipped, counted
};

/// Builds the grid from one channel's frames (in log order). InputError if there are fewer than 2 frames or the
/// rate cannot be measured (frame numbers or times not increasing).
MarkerTable buildTable(const std::vector<WorldMarkers>& frames, const std::string& channel);

/// The world-frame markers of a row as the gait event detector wants them (present markers only).
std::vector<Marker> rowMarkers(const MarkerTable& t, size_t row);

void writeC3d(const std::string& path, const MarkerTable& t, const std::vector<Event>& events);
/// up: kZ writes the world frame as is; kY writes (X, Y, Z) = (x, z, -y): X forward, Y up, right-handed.
void writeTrc(const std::string& path, const MarkerTable& t, Up up);
void writeEventsCsv(const std::string& path, const MarkerTable& t, const std::vector<Event>& events);

/// TUM: `timestamp x y z qx qy qz qw`, timestamp in s since the epoch (us resolution), z = 0, the quaternion of
/// yaw about z. Valid poses only. Returns the rows written.
int64_t writeTum(const std::string& path, const std::vector<CartPose>& poses);
int64_t writeTum(const std::string& path, const std::vector<sim::TruthSample>& truth);
/// CSV with a header line: every field of cart_pose_t, s.d. from the covariance's diagonal, valid 0/1.
int64_t writePosesCsv(const std::string& path, const std::vector<CartPose>& poses, int64_t t0_us);
int64_t writeTruthCsv(const std::string& path, const std::vector<sim::TruthSample>& truth, int64_t t0_us);

struct Options {
  std::string out_dir;
  std::vector<Format> formats{Format::kC3d, Format::kTrc, Format::kCsv, Format::kTum};
  MarkerSource markers = MarkerSource::kAuto;
  Up trc_up = Up::kZ;
  std::vector<std::string> left_foot{"L_HEEL", "L_INSTEP", "L_TOE"};  ///< the estimator's foot.left_markers
  std::vector<std::string> right_foot{"R_HEEL", "R_INSTEP", "R_TOE"};
  bool events = true;  ///< gait events into the C3D (and events.csv)
  /// Called after each stage (the log read, the marker table, the events, each file written) with the stages done
  /// and in all: for a progress line (mocart/progress.hpp).
  std::function<void(int done, int total)> on_progress;
};

struct Summary {
  std::string channel;  ///< markers used ("" when no marker format was asked for)
  Method method{};
  size_t frames = 0, markers = 0;
  double rate_hz = 0.0;
  int64_t lost_frames = 0, missing_samples = 0, occluded_samples = 0, out_of_order = 0;
  int64_t foot_strikes = 0, foot_offs = 0;
  std::vector<std::pair<std::string, int64_t>> files;  ///< written, with their rows (frames, poses or events)
  std::string skipped;                                 ///< session_log::skippedReport
  /// The exported channels' junk left out (session_log: undecodable, implausible values, seq, stamps, frame numbers),
  /// one line per channel with its count per reason and its first and last time; empty if none.
  std::vector<std::string> warnings;
  int64_t junk_frames = 0;         ///< messages of the marker channel left out as junk
  std::vector<std::string> notes;  ///< what was not written, and why
};

/// Reads the log and writes the asked formats into opt.out_dir (created). InputError for a log without markers when
/// a marker format is asked for, or without any trajectory when only trajectories are; ConfigError for
/// --markers smoothed on a log without MARKERS_WORLD_SMOOTHED.
Summary run(const std::string& log_path, const Options& opt);
/// The summary as lines for stderr.
std::string render(const Summary& s);

}  // namespace mocart::tools::exporter
