// The foot-referenced method on recorded marker frames (the math of the real-data section's foot figures,
// mocart/tools/real_foot.hpp, and of mocart-import's axes for a marker file): the frames through FootReferenced,
// speeds as distance over time, the stance phases against a file's stored gait events.
#pragma once

#include "mocart/analysis/gait.hpp"
#include "mocart/analysis/real_data.hpp"
#include "mocart/core/foot_reference.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace mocart::tools::real_foot {

/// A marker file's frames as read (the file's axes, metres; NaN = not seen): a view of its labels, times (from the
/// first frame) and positions (per frame, per marker).
struct MarkerFrames {
  const std::vector<std::string>& labels;
  const std::vector<double>& times_s;
  const std::vector<std::vector<Eigen::Vector3d>>& frames_m;
};

/// A gait event stored in a marker file (heel strike, toe-off, ...), as the file names it.
struct StoredEvent {
  std::string context;  ///< "Left", "Right"; empty if the file has none (e.g. QTM: "LHS", "RTO")
  std::string label;    ///< "Foot Strike", "Foot Off", "LHS", "RTO", ...
  double time_s = 0;    ///< from the file's first frame, s
};

/// Every frame of a marker file through FootReferenced, with the smoother at the end.
struct FootRun {
  std::vector<double> times_s;
  std::vector<FootStep> steps;
  std::vector<double> raw_m, filtered_m, filtered_mps, smoothed_m, smoothed_mps;
  double filter_start_s = 0;  ///< first frame at which the filter had started (no standstill is assumed)
  double walked_m = 0;        ///< how far the feet moved in the file's frame (mean of the foot markers, first to last)
};

/// The file's frames, rotated into the cart frame (to_cart: file axes -> x forward, z up), through the method.
FootRun runFoot(const MarkerFrames& f, const Eigen::Matrix3d& to_cart, const FootConfig& c);

/// Speeds as distance over time, from the filter's start to the end of the recording (raw: the whole recording,
/// Eq. 1-2 as the paper computes it), m/s.
struct Speeds {
  double raw_mps = 0, filtered_mps = 0, smoothed_mps = 0;
  double from_s = 0, to_s = 0;
};
Speeds meanSpeeds(const FootRun& r);

/// Detected touch-downs (heel_strike) or lift-offs (toe-off) against the file's events of that kind: each event
/// matched with the nearest detection of the same foot within window_s.
struct EventTiming {
  int events = 0, matched = 0;
  double mean_abs_s = 0, max_abs_s = 0;  ///< over matched events, s
};
EventTiming scoreEvents(const FootRun& r, const std::vector<StoredEvent>& events, bool heel_strike,
                        double window_s = 0.25);

/// The gait detector's events (analysis/gait.hpp, the foot velocity algorithm: times from the file's first frame)
/// against the file's stored events of that kind, matched as scoreEvents does.
EventTiming scoreGaitEvents(const std::vector<gait::GaitEvent>& detected, const std::vector<StoredEvent>& events,
                            bool heel_strike, double first_s, double last_s, double window_s = 0.25);

/// The file's frames as gait frames (world frame: to_world turns the file's axes to z up), times from its first
/// frame.
std::vector<gait::GaitFrame> gaitFrames(const MarkerFrames& f, const Eigen::Matrix3d& to_world);

/// A foot configuration for a file: these marker labels, the stance height set from the file (its lowest foot
/// marker plus margin_m, as a standing trial would give it).
FootConfig footConfigFor(const MarkerFrames& f, const Eigen::Matrix3d& to_cart, const std::vector<std::string>& left,
                         const std::vector<std::string>& right, double margin_m);

/// The rotation about z that turns the feet's overall motion (first to last frame) onto +x, after up_to_z.
Eigen::Matrix3d alignWalkWithX(const MarkerFrames& f, const Eigen::Matrix3d& up_to_z,
                               const std::vector<std::string>& foot_labels);

/// A treadmill recording (Y up, X the direction of travel, as OpenSim's TRC and the RBDS C3D are): the belt is the
/// cart's motion, its speed (belt_mps, found as belt_note says) the reference. Its figures: the belt speed raw, live
/// and smoothed.
void treadmillFigures(real_data::Section& sec, const std::string& dataset, const MarkerFrames& f,
                      const std::vector<std::string>& left, const std::vector<std::string>& right, double margin_m,
                      double belt_mps, const std::string& belt_note);
/// An overground walk in a fixed lab frame (a still cart; stance height: the lowest foot marker + margin_m): the
/// apparent cart motion, and the stance phases' timing against the stored events.
void stillCartFigures(real_data::Section& sec, const std::string& dataset, const MarkerFrames& f,
                      const std::vector<StoredEvent>& events, const std::vector<std::string>& left,
                      const std::vector<std::string>& right, double margin_m);

}  // namespace mocart::tools::real_foot
