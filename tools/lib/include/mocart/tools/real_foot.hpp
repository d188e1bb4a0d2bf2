// The foot-referenced method on real recorded feet (../shared/data): the treadmill TRC (the belt is the cart's
// situation: its speed is the truth), the C3D overground walks (a still cart: the estimate must stay near zero) and
// their stored gait events (the stance phases the method detects, scored against them). mocart-eval's real-data
// section prints footOnRealFeet(); the tests check the same functions.
#pragma once

#include "mocart/analysis/gait.hpp"
#include "mocart/analysis/real_data.hpp"
#include "mocart/core/foot_reference.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace mocart::drivers {
struct MarkerFile;
struct MarkerEvent;
}  // namespace mocart::drivers

namespace mocart::tools::real_foot {

/// Belt speed of the treadmill TRC measured independently from the stance feet (MANIFEST.md: 1.12 m/s, interquartile
/// 1.07-1.14; 1.118 m/s is the figure).
constexpr double kTreadmillBeltMps = 1.118;
/// The treadmill running TRC's belt, measured from the stance feet (MANIFEST.md: about 3.8 m/s, 3.73-3.85 depending
/// on the part of stance used: good to about 2 %).
constexpr double kRunningBeltMps = 3.8;
/// The Fukuchi running C3D's belt: the trial's nominal 3.5 m/s (RBDS `T35`). A held-out check: nothing is fitted to it.
constexpr double kHeldOutRunningBeltMps = 3.5;

/// Every frame of a marker file through FootReferenced, with the smoother at the end.
struct FootRun {
  std::vector<double> times_s;
  std::vector<FootStep> steps;
  std::vector<double> raw_m, filtered_m, filtered_mps, smoothed_m, smoothed_mps;
  double filter_start_s = 0;  ///< first frame at which the filter had started (no standstill is assumed)
  double walked_m = 0;        ///< how far the feet moved in the file's frame (mean of the foot markers, first to last)
};

/// The file's frames, rotated into the cart frame (to_cart: file axes -> x forward, z up), through the method.
FootRun runFoot(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_cart, const FootConfig& c);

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
EventTiming scoreEvents(const FootRun& r, const std::vector<drivers::MarkerEvent>& events, bool heel_strike,
                        double window_s = 0.25);

/// The gait detector's events (analysis/gait.hpp, the foot velocity algorithm: times from the file's first frame)
/// against the file's stored events of that kind, matched as scoreEvents does.
EventTiming scoreGaitEvents(const std::vector<gait::GaitEvent>& detected,
                            const std::vector<drivers::MarkerEvent>& events, bool heel_strike, double first_s,
                            double last_s, double window_s = 0.25);

/// The file's frames as gait frames (world frame: to_world turns the file's axes to z up), times from its first
/// frame.
std::vector<gait::GaitFrame> gaitFrames(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_world);

/// A foot configuration for a file: these marker labels, the stance height set from the file (its lowest foot
/// marker plus margin_m, as a standing trial would give it).
FootConfig footConfigFor(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_cart,
                         const std::vector<std::string>& left, const std::vector<std::string>& right, double margin_m);

/// The rotation about z that turns the feet's overall motion (first to last frame) onto +x, after up_to_z.
Eigen::Matrix3d alignWalkWithX(const drivers::MarkerFile& f, const Eigen::Matrix3d& up_to_z,
                               const std::vector<std::string>& foot_labels);

/// The treadmill belt speeds (raw, live filter, smoothed): walking vs kTreadmillBeltMps, running vs kRunningBeltMps
/// and, held out, kHeldOutRunningBeltMps; each C3D walk's apparent motion with the cart still (m and % of the
/// distance walked) and the stance phases against the stored gait events. Absent files are skipped lines.
real_data::Section footOnRealFeet(const std::string& data_dir);

}  // namespace mocart::tools::real_foot
