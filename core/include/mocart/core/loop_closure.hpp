// Closed-path error distribution (the paper: "for closed paths, a possible compensation is to distribute the
// error over the entire trajectory so that the start and end points match correctly"). At the end of a session that
// is closed (the cart is back on its start mark), one more measurement at the last step says so: position = start
// within closed_path.position_sd_m, heading = start + 2 pi n within heading_sd_deg (n the nearest whole number of
// turns) when that is known (closed_path.heading same, or auto and the net turn is within a few s.d. of whole turns;
// otherwise position only). A fixed-interval smoother then moves every earlier pose by its cross-covariance with
// the end:
//   x_k|N = x_k + C_k,N H^T (H P_N H^T + R)^-1 (z - H x_N)
// so the correction follows how each method's uncertainty grew along the path (Kelly's laws), not time.
// - fused_closed: the fused filter's own history (FusedFilter::closedSmoothed, RTS with the constraint at the last
// knot).
// - gyro_closed: the gyro method's track (Eq. 5) has no covariance; closeGyroTrack builds an error-state model along
//   its (ds, dyaw) steps from the session's noise figures and applies the constraint (docs/closed_path.md).
// Pure: no files, no clock.
#pragma once

#include "mocart/core/fixed_markers.hpp"
#include "mocart/core/method.hpp"
#include "mocart/core/odometry.hpp"
#include "mocart/core/registry.hpp"
#include "mocart/core/samples.hpp"

#include <Eigen/Core>
#include <Eigen/LU>

#include <string>
#include <vector>

namespace mocart {

/// The methods whose end is constrained to the start: their return and heading errors at return (Eq. 7-8) are ~0
/// by construction, not figures (the evaluation leaves them out); their figure is the error along the path.
constexpr bool endConstrained(Method m) { return m == Method::kGyroClosed || m == Method::kFusedClosed; }

/// How a method's track ends: what detection (closed_path.mode auto without SESSION_INFO) looks at.
struct TrackEnd {
  bool valid = false;        ///< the track has a valid pose after its first
  double gap_m = kNaN;       ///< the last valid pose's distance from the first pose (the start mark), m
  double travel_m = 0.0;     ///< distance rolled, |d distance| summed, m
  double still_end_s = 0.0;  ///< how long the track stands still at its end (speed under 1 mm/s), s
};
/// The track in time order; its first pose is the start (the world frame's origin).
TrackEnd trackEnd(const std::vector<CartPose>& track);

enum class ClosedPathReason : int {
  kModeOpen = 0,   ///< closed_path.mode open
  kModeClosed,     ///< closed_path.mode closed
  kSessionClosed,  ///< auto, SESSION_INFO says closed
  kSessionOpen,    ///< auto, SESSION_INFO says open
  kDetected,       ///< auto, no SESSION_INFO: the track returns to its start and stands still
  kNotDetected,    ///< auto, no SESSION_INFO: it does not
  kNoValidTrack,   ///< closed, but the method has no valid pose to constrain
};
struct ClosedPathDecision {
  bool closed = false;
  ClosedPathReason reason = ClosedPathReason::kModeOpen;
};
/// Whether a method's track is corrected (closed_path.mode, session_closed, detection on end).
ClosedPathDecision decideClosedPath(const ClosedPathConfig& c, const TrackEnd& end);
/// One line: whether and why (for mocart-offline's log).
std::string describeClosedPath(const ClosedPathDecision& d, const TrackEnd& end, const ClosedPathConfig& c);

/// Why the end heading is, or is not, constrained (closed_path.heading).
enum class HeadingClosure : int {
  kSame = 0,     ///< closed_path.heading same
  kFree,         ///< closed_path.heading free
  kDetected,     ///< auto: the net turn is within heading_gate_sigma of a whole number of turns
  kNotDetected,  ///< auto: it is not (the cart did not come back turned as it started): position only
};
struct HeadingDecision {
  bool same = true;  ///< the end heading is constrained to the start heading plus whole turns
  HeadingClosure reason = HeadingClosure::kSame;
  double turn_rad = kNaN;    ///< the method's net turn, end heading - start heading
  int turns = 0;             ///< the nearest whole number of turns
  double gap_rad = kNaN;     ///< the net turn less those whole turns
  double sd_rad = kNaN;      ///< s.d. of that gap: the method's own heading s.d. at the end with heading_sd_deg
  double gate_sigma = kNaN;  ///< closed_path.heading_gate_sigma it was judged with
};
/// The heading part of the end constraint for a method whose heading went from start_yaw to end_yaw, with variance
/// end_yaw_var (rad^2) at the end.
HeadingDecision decideHeading(const ClosedPathConfig& c, double start_yaw_rad, double end_yaw_rad, double end_yaw_var);
/// One line: whether the heading is constrained and why.
std::string describeHeading(const HeadingDecision& h);

/// What a method's finish() did about a closed path, for its counters (appendClosedPathCounters).
struct ClosedPathOutcome {
  bool finished = false;  ///< finish() ran (the counters exist only then: offline, never live)
  TrackEnd end;
  ClosedPathDecision decision;
  HeadingDecision heading;  ///< when closed
  int64_t poses = 0;        ///< closed poses made
};
/// After finish(): <method>_closed_poses (0 if open), and the detection's figures <method>_closed_end_gap_mm (-1 if
/// no valid pose), _closed_travel_m, _closed_still_end_ms; when closed the heading's: _closed_heading (1 same, 0
/// free), _closed_heading_reason (HeadingClosure), _closed_turn_mdeg, _closed_heading_gap_mdeg,
/// _closed_heading_sd_mdeg, _closed_heading_gate_csd (hundredths of a s.d.); from which mocart-offline says whether and
/// why (closedPathOutcomeFromCounters). Nothing before finish().
void appendClosedPathCounters(const std::string& method, const ClosedPathOutcome& o, NamedCounters& out);
/// The track end and the closed poses of `method` read back from the counters (nullopt-like: finished false if the
/// method has none).
ClosedPathOutcome closedPathOutcomeFromCounters(const std::string& method, const NamedCounters& counters);

/// The end constraint as a measurement of (x, y, yaw) at the last step; of (x, y) alone when the heading is free
/// (its row then measures nothing: a zero row of H, no innovation, unit noise).
struct EndConstraint {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  ///< start x, y (m) and start yaw + 2 pi n (rad)
  Eigen::Matrix3d R = Eigen::Matrix3d::Zero();       ///< its noise: position_sd_m^2, position_sd_m^2, heading_sd^2
  HeadingDecision heading;                           ///< whether the heading is constrained (heading.same)
  /// The rows of H: 1 for x and y, heading.same ? 1 : 0 for yaw.
  double headingRow() const { return heading.same ? 1.0 : 0.0; }
};
/// The constraint for a track that started at `start` and ends with heading end_yaw_rad, its variance end_yaw_var
/// (decideHeading; n = nearest whole turns).
EndConstraint endConstraint(const ClosedPathConfig& c, const CartPose& start, double end_yaw_rad, double end_yaw_var);

/// The rows of the end constraint's measurement: the position and the heading at the last step.
enum EndConstraintRow : int { kEndX = 0, kEndY = 1, kEndYaw = 2 };

/// The end constraint's H for a state whose pose is (ix, iy, iyaw): it measures x, y and (heading.same) yaw.
template <int N>
Eigen::Matrix<double, 3, N> endConstraintRows(const EndConstraint& c, int ix, int iy, int iyaw) {
  Eigen::Matrix<double, 3, N> H = Eigen::Matrix<double, 3, N>::Zero();
  H(kEndX, ix) = H(kEndY, iy) = 1.0;
  H(kEndYaw, iyaw) = c.headingRow();
  return H;
}
/// The end constraint's innovation at x, target - H x (none on a free heading's row).
template <int N>
Eigen::Vector3d endConstraintInnovation(const Eigen::Matrix<double, N, 1>& x, const EndConstraint& c,
                                        const Eigen::Matrix<double, 3, N>& H) {
  Eigen::Vector3d nu = c.target - H * x;
  if (!c.heading.same) nu(kEndYaw) = 0.0;
  return nu;
}

/// A Kalman update of (x, P) by the end constraint on the states (ix, iy, iyaw) (Joseph form).
template <int N>
void applyEndConstraint(Eigen::Matrix<double, N, 1>& x, Eigen::Matrix<double, N, N>& P, const EndConstraint& c, int ix,
                        int iy, int iyaw) {
  const Eigen::Matrix<double, 3, N> H = endConstraintRows<N>(c, ix, iy, iyaw);
  const Eigen::Vector3d nu = endConstraintInnovation<N>(x, c, H);
  const Eigen::Matrix3d S = H * P * H.transpose() + c.R;
  const Eigen::Matrix<double, N, 3> K = P * H.transpose() * S.inverse();
  x += K * nu;
  const Eigen::Matrix<double, N, N> I_KH = Eigen::Matrix<double, N, N>::Identity() - K * H;
  P = I_KH * P * I_KH.transpose() + K * c.R * K.transpose();
  P = 0.5 * (P + P.transpose());
}

/// The errors of a gyro-enhanced odometry track (Eq. 5) as an error-state model (docs/closed_path.md): position,
/// heading, the bias estimate's error, the gyro scale error and the wheels' distance scale error.
struct GyroTrackModel {
  double scale_factor = 1.0;                ///< gyro.scale_factor (the heading change per raw radian)
  double arw_rad_per_sqrt_s = 5.0e-4;       ///< gyro.arw_rad_per_sqrt_s: white noise on every heading change
  double rrw_radps_per_sqrt_s = 4.0e-5;     ///< gyro.rate_random_walk_radps_per_sqrt_s: the bias's random walk
  double bias_sd_radps = 1.0e-4;            ///< s.d. of the bias estimate's error when the cart starts, rad/s raw
  double gyro_scale_sd = 0.01;              ///< prior s.d. of the gyro scale error (gyro.scale_sd)
  double wheel_scale_sd = 0.02;             ///< prior s.d. of the distance scale error (cart.distance_scale_sd)
  double roll_noise_m_per_sqrt_m = 2.0e-3;  ///< each wheel's rolling noise (cart.roll_noise_m_per_sqrt_m)
};
/// States of the gyro track's error model (truth minus track).
enum GyroTrackState : int { kGx = 0, kGy = 1, kGyaw = 2, kGbias = 3, kGgyroScale = 4, kGwheelScale = 5 };
constexpr int kGyroTrackStates = 6;
using GyroTrackVec = Eigen::Matrix<double, kGyroTrackStates, 1>;
using GyroTrackMat = Eigen::Matrix<double, kGyroTrackStates, kGyroTrackStates>;

/// One moving step of the error model, from track pose a to b: the transition F (the Jacobian of
/// gyroTrackErrorStep at zero error) and the process noise Q (the gyro's angle random walk on the heading change,
/// both wheels' rolling on the distance, the bias's random walk).
struct GyroTrackStep {
  GyroTrackMat F = GyroTrackMat::Identity();
  GyroTrackMat Q = GyroTrackMat::Zero();
};
GyroTrackStep gyroTrackStep(const CartPose& a, const CartPose& b, const GyroTrackModel& m);
/// The error at b from the error e_a at a, the step F linearises: the truth starts at a + e_a, turns by
/// (1 + gyro scale)(dyaw - scale_factor T bias error) and rolls (1 + wheel scale) ds along its mean heading, where
/// (ds, dyaw) is the track's step over T; the parameter errors carry over.
GyroTrackVec gyroTrackErrorStep(const CartPose& a, const CartPose& b, const GyroTrackModel& m, const GyroTrackVec& e_a);

/// The model from the session's own figures: the bias's error after a standstill of still_start_s at the start (the
/// mean of the raw rate over it: ARW / sqrt(T), plus the random walk's RRW^2 T / 3); the turn-on s.d. if there was
/// none (the gyro method then has no bias and its poses are not valid). The scale and rolling figures are what
/// calibration left unknown (u), the same the fused filter starts from.
GyroTrackModel gyroTrackModel(const GyroCalibration& g, const OdometryUncertainty& u, double still_start_s);
/// How long the track stands still at its start before it first moves, s.
double stillAtStartS(const std::vector<CartPose>& track);

/// The (x, y, yaw) error covariance of the gyro track's end under the model (before any constraint): what
/// decideHeading weighs the net turn against.
Eigen::Matrix3d gyroTrackEndCovariance(const std::vector<CartPose>& track, const GyroTrackModel& model);

/// The gyro track corrected by the end constraint: every pose moved by its error's cross-covariance with the end
/// (exact fixed-interval smoothing of the linear error model: the RTS smoother's result with the constraint the
/// only measurement), method set to `as`, covariance the smoothed (x, y, yaw) covariance. The heading error starts
/// when the cart first moves (the gyro method holds its heading at 0 before). Empty if the track has no valid pose.
std::vector<CartPose> closeGyroTrack(const std::vector<CartPose>& track, const GyroTrackModel& model,
                                     const EndConstraint& c, Method as = Method::kGyroClosed);

}  // namespace mocart
