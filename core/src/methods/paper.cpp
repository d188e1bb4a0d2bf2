// The paper's methods as the estimator drives them (method.hpp); the registry (registry.hpp) names their factories.
#include "mocart/core/estimator.hpp"
#include "mocart/core/loop_closure.hpp"
#include "mocart/core/method.hpp"

#include <cmath>

namespace mocart {

namespace {

/// A value in rad/s as an integer number of nrad/s for STATUS (0 if not finite).
int64_t nano(double v) { return std::isfinite(v) ? static_cast<int64_t>(std::llround(v * 1e9)) : 0; }

/// Eq. 3-4.
class OdomMethod : public EstimationMethod {
 public:
  explicit OdomMethod(const EstimatorConfig& c) : odom_(c.wheels) {}
  void encoders(const EncoderSample& e, bool rebase, std::vector<CartPose>& poses) override {
    if (rebase) odom_.rebase(e);
    poses.push_back(odom_.update(e));
  }
  void saveState(StateWriter& w) const override { odom_.save(w); }
  bool restoreState(StateReader& r) override { return odom_.restore(r); }

 private:
  WheelOdometry odom_;
};

/// Steps of the gyro track kept for the closed-path correction: 2 h at 100 Hz (56 bytes a step). A longer session
/// gets no gyro_closed poses (counter gyro_history_overflow).
constexpr size_t kGyroHistorySteps = 720000;

/// Eq. 5; at the end of a recording of a closed path, the track with its end constraint spread over it (gyro_closed,
/// loop_closure.hpp).
class GyroMethod : public EstimationMethod {
 public:
  explicit GyroMethod(const EstimatorConfig& c)
      : gyro_(c.wheels, c.gyro_bias, c.gyro), cal_(c.gyro), uncertainty_(c.uncertainty), closed_cfg_(c.closed_path) {}
  void encoders(const EncoderSample& e, bool rebase, std::vector<CartPose>& poses) override {
    if (rebase) gyro_.rebase(e);
    poses.push_back(gyro_.update(e));
    keep(poses.back());
  }
  void finish(std::vector<CartPose>& poses) override {
    closed_.finished = true;
    if (history_overflow_ || resumed_) return;  // the track is not the whole session from its start
    std::vector<CartPose> track;
    track.reserve(history_.size());
    for (const Step& s : history_) {
      CartPose p;
      p.time_us = s.time_us;
      p.method = Method::kGyro;
      p.x_m = s.x_m, p.y_m = s.y_m, p.yaw_rad = s.yaw_rad, p.distance_m = s.distance_m;
      p.forward_speed_mps = s.speed_mps, p.yaw_rate_radps = s.yaw_rate_radps, p.valid = s.valid;
      track.push_back(p);
    }
    closed_.end = trackEnd(track);
    closed_.decision = decideClosedPath(closed_cfg_, closed_.end);
    if (!closed_.decision.closed) return;
    const GyroTrackModel model = gyroTrackModel(cal_, uncertainty_, stillAtStartS(track));
    const EndConstraint ec =
        endConstraint(closed_cfg_, track.front(), track.back().yaw_rad, gyroTrackEndCovariance(track, model)(2, 2));
    closed_.heading = ec.heading;
    const std::vector<CartPose> c = closeGyroTrack(track, model, ec);
    closed_.poses = static_cast<int64_t>(c.size());
    poses.insert(poses.end(), c.begin(), c.end());
  }
  bool gyro(const GyroSample& g) override { return gyro_.addGyro(g); }
  void counters(NamedCounters& out) const override {
    out.emplace_back("gyro_bias_ready", gyro_.biasReady() ? 1 : 0);
    out.emplace_back("gyro_history_overflow", history_overflow_ ? 1 : 0);
    appendClosedPathCounters("gyro", closed_, out);
  }
  void gauges(NamedCounters& out) const override {
    out.emplace_back("gyro_bias_state", static_cast<int64_t>(gyro_.biasState()));
    out.emplace_back("gyro_bias_nradps", nano(gyro_.biasEstimate()));
  }
  void saveState(StateWriter& w) const override { gyro_.save(w); }
  bool restoreState(StateReader& r) override {
    history_.clear();
    resumed_ = true;
    return gyro_.restore(r);
  }

 private:
  struct Step {
    int64_t time_us;
    double x_m, y_m, yaw_rad, distance_m;
    float speed_mps, yaw_rate_radps;
    bool valid;
  };
  void keep(const CartPose& p) {
    if (history_.size() >= kGyroHistorySteps) {
      history_overflow_ = true;
      history_.clear();
      history_.shrink_to_fit();
    }
    if (history_overflow_) return;
    history_.push_back(Step{p.time_us, p.x_m, p.y_m, p.yaw_rad, p.distance_m, static_cast<float>(p.forward_speed_mps),
                            static_cast<float>(p.yaw_rate_radps), p.valid});
  }
  GyroOdometry gyro_;
  GyroCalibration cal_;
  OdometryUncertainty uncertainty_;  // the closed-path model's scale and rolling figures
  ClosedPathConfig closed_cfg_;
  std::vector<Step> history_;
  bool history_overflow_ = false;
  bool resumed_ = false;
  ClosedPathOutcome closed_;
};

/// Frames of the foot filter kept for the smoother: 2 h at 100 Hz (about 170 bytes a frame). A longer session gets
/// no foot_smoothed poses (counter foot_history_overflow) rather than unbounded memory in a live estimator.
constexpr size_t kFootHistoryFrames = 720000;

/// Eq. 1-2: the filtered pose (foot) and the raw leap-frog (foot_raw) from one stance detection; at the end of a
/// recording, the filter smoothed over all of it (foot_smoothed).
class FootMethod : public EstimationMethod {
 public:
  explicit FootMethod(const EstimatorConfig& c) : foot_(c.foot) { foot_.recordHistory(kFootHistoryFrames); }
  void mocap(const MocapFrame& f, std::vector<CartPose>& poses) override {
    foot_.update(f);
    poses.push_back(foot_.filteredPose());
    poses.push_back(foot_.rawPose());
  }
  void finish(std::vector<CartPose>& poses) override {
    for (const FootSmoothedStep& s : foot_.smoothed()) {
      CartPose p;
      p.time_us = s.time_us;
      p.method = Method::kFootSmoothed;
      p.x_m = s.distance_m;
      p.distance_m = s.distance_m;
      p.forward_speed_mps = s.speed_mps;
      p.covariance[0] = s.distance_var_m2;  // (x, x); y and yaw: 0 as for foot (a distance along a straight path)
      p.covariance[4] = 0.0;
      p.covariance[8] = 0.0;
      p.valid = true;
      poses.push_back(p);
    }
  }
  void counters(NamedCounters& out) const override {
    const FootCounters& f = foot_.counters();
    out.emplace_back("foot_frames_without_stance", f.frames_without_stance);
    out.emplace_back("foot_gated", f.gated);
    out.emplace_back("foot_reacquired", f.reacquired);
    out.emplace_back("foot_stance_corrected", f.stance_corrected);
    out.emplace_back("foot_frame_gaps", f.frame_gaps);
    out.emplace_back("foot_not_planted", f.not_planted);
    out.emplace_back("foot_history_overflow", f.history_overflow);
  }
  void gauges(NamedCounters& out) const override {
    out.emplace_back("stance_foot", static_cast<int64_t>(foot_.stance()));
  }
  void saveState(StateWriter& w) const override { foot_.save(w); }
  bool restoreState(StateReader& r) override { return foot_.restore(r); }

 private:
  FootReferenced foot_;
};

}  // namespace

std::unique_ptr<EstimationMethod> makeFootMethod(const EstimatorConfig& c) { return std::make_unique<FootMethod>(c); }
std::unique_ptr<EstimationMethod> makeOdomMethod(const EstimatorConfig& c) { return std::make_unique<OdomMethod>(c); }
std::unique_ptr<EstimationMethod> makeGyroMethod(const EstimatorConfig& c) { return std::make_unique<GyroMethod>(c); }

}  // namespace mocart
