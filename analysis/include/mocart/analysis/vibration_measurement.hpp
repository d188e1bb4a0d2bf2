// The vibration measured as the paper did (docs/vibration.md): stationary markers (labels matching a regex) seen
// from the cart in the world frame, each visible run high-pass filtered (zero-phase Butterworth, analysis/signal.hpp),
// its edges discarded, the rest pooled per world axis with the cart still and moving; the standard deviations for
// the raw markers (MARKERS_WORLD with VIBRATION's removed offset added back), the live-compensated ones
// (MARKERS_WORLD as published, when VIBRATION says applied) and the offline ones (MARKERS_WORLD_SMOOTHED, raw or
// compensated by VIBRATION_SMOOTHED), the paper's row beside them, and the position spectrum (Welch).
#pragma once

#include "mocart/analysis/signal.hpp"
#include "mocart/core/estimator.hpp"

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mocart::eval::vibration {

/// The paper's figures: "standard deviations of up to 2.27 mm, as opposed to 0.024 mm with the cart not moving".
inline constexpr double kPaperMovingM = 2.27e-3;
inline constexpr double kPaperStillM = 0.024e-3;

struct Options {
  std::string stationary = "^STILL_";  ///< ECMAScript regex on the marker label (searched, not matched whole)
  int order = 4;                       ///< Butterworth high-pass order (per pass; zero-phase doubles the slope)
  double cutoff_hz = 5.0;              ///< its cut-off (-3 dB per pass, -6 dB forward-backward), Hz
  double still_speed_mps = 0.02;       ///< the cart is still below this speed (from the markers' cart pose)
  double speed_window_s = 0.1;         ///< the speed is the pose's displacement over this window, centred, s
  int max_gap_frames = 2;              ///< up to this many missing frames are bridged (interpolated, not counted)
  double min_run_s = 2.0;              ///< shorter visible runs are dropped (counted)
  double edge_s = 0.5;                 ///< the filter's transient: discarded at each end of a run, s
  int welch_segment = 256;             ///< Welch segment, samples (Hann, 50 % overlap)
};

/// Pooled high-passed s.d. per world axis (x, y, z) for one cart state.
struct AxisSd {
  int64_t samples = 0;
  double sd_m[3] = {0.0, 0.0, 0.0};  ///< NaN-free only when samples >= 2
  double largest() const;            ///< the largest of the three ("up to", as the paper reports it); NaN if none
};

/// One column of the table: one channel of world markers, as it is or with the removed shake added back.
struct Source {
  std::string name;         ///< raw | live compensated | offline raw | offline compensated
  std::string description;  ///< where the positions come from (for the report)
  AxisSd still, moving;
  int64_t runs = 0;           ///< visible runs filtered and pooled
  int64_t runs_short = 0;     ///< runs shorter than min_run_s: dropped
  int64_t samples_short = 0;  ///< their samples
  int64_t samples_edge = 0;   ///< samples discarded as the filter's edge transient
  /// Samples within edge_s of a start or stop of the cart (or of an unknown speed): the filter's transient there
  /// mixes the two states, so they are pooled in neither.
  int64_t samples_transition = 0;
  int64_t samples_bridged = 0;  ///< missing samples interpolated across gaps <= max_gap_frames (not pooled)
  int64_t gaps_split = 0;       ///< longer gaps: the run split there
  int64_t frames_restored = 0;  ///< frames whose removed shake was added back (raw from compensated)
  signal::Spectrum spectrum;    ///< position PSD, the three axes summed, m^2/Hz, unfiltered (whole runs)
};

/// One session's measurement.
struct SessionVibration {
  std::string session;  ///< the log's name without .lcmlog
  std::string log_path;
  std::vector<std::string> markers;  ///< the stationary labels found
  double rate_hz = 0.0;              ///< the markers' frame rate (median interval)
  Options options;
  std::vector<Source> sources;
  int64_t vibration_messages = 0, vibration_applied = 0;  ///< VIBRATION
  int64_t smoothed_messages = 0, smoothed_applied = 0;    ///< VIBRATION_SMOOTHED
  int64_t undecodable = 0;                                ///< messages of these four channels that did not decode
  std::string spectrum_png;                               ///< file name in the report folder, "" if none drawn
};

/// One frame's removed shake (vibration_t): cart frame, observed minus still, m.
struct Offset {
  bool applied = false;
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
};

/// The frames with the removed shake added back: every marker of a frame whose offset (by frame number) was
/// applied gets R(yaw) * offset_m added (the world frame's shake). restored counts those frames.
std::vector<WorldMarkers> addBack(const std::vector<WorldMarkers>& frames, const std::map<int64_t, Offset>& offsets,
                                  int64_t* restored = nullptr);

/// The stationary markers of frames (labels matching opt.stationary) measured as one column. rate_hz 0 = from the
/// frames' median interval. std::invalid_argument for a bad regex or filter (naming the option).
Source measure(const std::string& name, const std::vector<WorldMarkers>& frames, const Options& opt,
               double rate_hz = 0.0);

/// The labels of frames matching opt.stationary, in order of first appearance.
std::vector<std::string> stationaryLabels(const std::vector<WorldMarkers>& frames, const Options& opt);

/// The stationary markers of a session measured into sv (sv.options): its labels, frame rate and one Source per
/// column present (raw, live compensated from MARKERS_WORLD and `live`; offline raw and compensated from the
/// smoothed frames and `offline`). sv.markers stays empty when no stationary marker is in the frames.
void measureSession(SessionVibration& sv, const std::vector<WorldMarkers>& world,
                    const std::vector<WorldMarkers>& smoothed, const std::map<int64_t, Offset>& live,
                    const std::map<int64_t, Offset>& offline);

}  // namespace mocart::eval::vibration
