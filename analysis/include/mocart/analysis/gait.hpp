// Gait events and stride metrics from world-frame foot markers (pure: Eigen + std; docs/gait.md).
//
// Events: the foot velocity algorithm (FVA, O'Connor, Thorpe, O'Malley & Vaughan 2007, Gait & Posture 25:469-474),
// on the forefoot. A swing is a run of frames in which the foot centre (the mean of its markers) moves faster than
// EventConfig::swing_speed_mps horizontally; its foot off (toe-off) is the peak of the forefoot's vertical velocity
// before the swing's fastest frame, its foot strike (heel strike) the trough of the forefoot's vertical velocity
// after it. The forefoot is every marker of the foot but the heel (the first label): as the heel lands the forefoot
// still comes down fastest, and it is the last part to leave the floor (on the C3D walks in ../shared/data the
// forefoot's extrema are 3-10 ms from the stored events, the heel-toe midpoint's of the original FVA up to 60 ms).
// Velocities are central differences, the mean over the markers seen at both ends (a marker that drops out does not
// make a jump). Only horizontal speed norms and vertical velocities are used: the detector does not depend on the
// direction of walking (paths turn) and works while the cart moves (the markers are in the world frame).
//
// Metrics (per stride, the standard spatio-temporal definitions of an instrumented walkway such as GAITRite, with
// the footprint taken as the heel marker's median position over the stance):
//   stride   from one foot strike of a foot to its next foot strike;
//   stride length  distance between the two footprints of that foot, m;
//   step length    the current footprint's distance from the other foot's preceding footprint along the line of
//                  progression (the stride's direction: from the foot's previous footprint to the current one), m;
//   step width     the other foot's preceding footprint's distance from that line (perpendicular), m;
//   stride time    the stride's duration, s; step time: from the other foot's preceding foot strike, s;
//   cadence        60 / step time, steps/min (a session's: 60 / its mean step time, statsOf);
//   speed          stride length / stride time, m/s;
//   stance time    foot strike to foot off of the same foot (the stride's first stance), s;
//   swing time     that foot off to the stride's closing foot strike, s;
//   distance       the distance walked at the stride's start: the sum of step lengths from the first footfall, m.
#pragma once

#include "mocart/core/foot_reference.hpp"
#include "mocart/core/samples.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace mocart::gait {

enum class EventKind : int8_t { kFootStrike = 1, kFootOff = 2 };  // heel strike, toe-off
struct GaitEvent {
  int64_t time_us;
  Foot foot;
  EventKind kind;
};
struct FootLabels {  // marker labels of each foot (heel first)
  std::vector<std::string> left, right;
};
struct GaitFrame {  // world frame (z up)
  int64_t time_us;
  std::vector<Marker> markers;
};

/// The detector's thresholds (docs/gait.md).
struct EventConfig {
  /// The foot centre's velocity is a central difference over this span (about), s.
  double velocity_span_s = 0.05;
  /// A foot whose centre moves faster than this horizontally is swinging, m/s.
  double swing_speed_mps = 0.5;
  /// A shorter run above swing_speed_mps is not a swing (noise, a shuffle), unless the recording cuts it, s.
  double min_swing_s = 0.10;
  /// The foot off is searched this long before the swing's start, the foot strike this long after its end, s.
  double search_s = 0.25;
  /// A vertical-velocity peak (foot off) or trough (foot strike) smaller than this in magnitude is no event, m/s.
  double min_event_vz_mps = 0.05;
  /// Velocities are not taken across a longer gap between frames in which the foot is seen (occlusion), s.
  double max_gap_s = 0.10;
};

/// Every foot strike and foot off of both feet, in time order. Frames must be in time order; markers are matched by
/// label, invisible or non-finite ones are left out (a foot with no marker seen has no velocity in that frame).
std::vector<GaitEvent> detectEvents(const std::vector<GaitFrame>& frames, const FootLabels& feet,
                                    const EventConfig& cfg = {});

/// One foot's contact with the floor: its foot strike, its following foot off, where it stood.
struct Footfall {
  Foot foot = Foot::kNone;
  int64_t strike_us = 0;
  int64_t off_us = -1;                                       ///< -1: no foot off seen before the next strike
  Eigen::Vector2d heel_m = Eigen::Vector2d::Constant(kNaN);  ///< footprint: median heel position in stance, world m
};

/// The footfalls of the detected events: each foot strike with the same foot's next foot off (before its next foot
/// strike) and the heel's (first label's; else the foot centre's) median world position between them (per
/// coordinate), the window ending at the next swing's start in any case (cfg.swing_speed_mps: a missed foot off).
std::vector<Footfall> footfalls(const std::vector<GaitEvent>& events, const std::vector<GaitFrame>& frames,
                                const FootLabels& feet, const EventConfig& cfg = {});

struct StrideConfig {
  double max_stride_s = 2.5;  ///< a longer stride is a gap (a missed event or a stop): no stride, s
};

/// One stride (see the definitions at the top); NaN where a part is missing (no foot off: stance and swing).
struct Stride {
  Foot foot = Foot::kNone;
  int64_t start_us = 0, end_us = 0;
  double distance_m = kNaN;
  double step_length_m = kNaN, stride_length_m = kNaN, step_width_m = kNaN;
  double stride_time_s = kNaN, step_time_s = kNaN, cadence_spm = kNaN, speed_mps = kNaN;
  double stance_s = kNaN, swing_s = kNaN;
};

struct StrideCounters {
  int64_t footfalls = 0;
  int64_t strides = 0;
  int64_t too_long = 0;         ///< same-foot footfalls further apart than max_stride_s: no stride
  int64_t not_alternating = 0;  ///< not exactly one footfall of the other foot between them: no stride
};

/// The strides of a footfall sequence (time order; either source: detected, or a simulation's true footfalls).
std::vector<Stride> strides(const std::vector<Footfall>& falls, const StrideConfig& cfg = {},
                            StrideCounters* counters = nullptr);

/// Mean, s.d. (n - 1) and coefficient of variation (s.d. / mean, %) of the finite values.
struct Stat {
  int n = 0;
  double mean = kNaN, sd = kNaN, cv_pct = kNaN;
};
struct SideStats {
  Stat left, right, both;
};

/// A metric of Stride: its key (CSV column), its name and unit, the member.
struct MetricInfo {
  const char* key;
  const char* name;
  const char* unit;
  double Stride::*member;
};
/// step_length_m, stride_length_m, step_width_m, stride_time_s, step_time_s, cadence_spm, speed_mps, stance_s,
/// swing_s (the report's rows, in this order).
const std::vector<MetricInfo>& metrics();

Stat statOf(const std::vector<double>& values);
/// A metric's statistics per side and both. Cadence's mean is 60 / the mean step time (steps per minute of walking:
/// the mean of the per-stride 60 / step time would grow with the events' timing noise), its s.d. the per-stride one.
SideStats statsOf(const std::vector<Stride>& s, double Stride::*member);

}  // namespace mocart::gait
