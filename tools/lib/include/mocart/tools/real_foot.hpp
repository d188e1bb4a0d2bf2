// The foot-referenced method on real recorded feet (../shared/data): the treadmill TRC (the belt is the cart's
// situation: its speed is the truth), the C3D overground walks (a still cart: the estimate must stay near zero) and
// their stored gait events (the stance phases the method detects, scored against them). mocart-eval's real-data
// section prints footOnRealFeet(); the tests check the same functions. The math is mocart/analysis/real_foot.hpp;
// here the files are read.
#pragma once

#include "mocart/analysis/real_foot.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace mocart::drivers {
struct MarkerFile;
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

/// A marker file's frames as the analysis takes them (a view: f must outlive it).
MarkerFrames framesOf(const drivers::MarkerFile& f);
/// A marker file's stored gait events.
std::vector<StoredEvent> eventsOf(const drivers::MarkerFile& f);

/// The analysis's runFoot, footConfigFor and alignWalkWithX on a marker file as read.
FootRun runFoot(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_cart, const FootConfig& c);
FootConfig footConfigFor(const drivers::MarkerFile& f, const Eigen::Matrix3d& to_cart,
                         const std::vector<std::string>& left, const std::vector<std::string>& right, double margin_m);
Eigen::Matrix3d alignWalkWithX(const drivers::MarkerFile& f, const Eigen::Matrix3d& up_to_z,
                               const std::vector<std::string>& foot_labels);

/// The treadmill belt speeds (raw, live filter, smoothed): walking vs kTreadmillBeltMps, running vs kRunningBeltMps
/// and, held out, kHeldOutRunningBeltMps; each C3D walk's apparent motion with the cart still (m and % of the
/// distance walked) and the stance phases against the stored gait events. Absent files are skipped lines.
real_data::Section footOnRealFeet(const std::string& data_dir);

}  // namespace mocart::tools::real_foot
