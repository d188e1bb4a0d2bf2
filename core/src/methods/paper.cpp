// The paper's methods as the estimator drives them (method.hpp); the registry (registry.hpp) names their factories.
#include "mocart/core/estimator.hpp"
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

/// Eq. 5.
class GyroMethod : public EstimationMethod {
 public:
  explicit GyroMethod(const EstimatorConfig& c) : gyro_(c.wheels, c.gyro_bias, c.gyro) {}
  void encoders(const EncoderSample& e, bool rebase, std::vector<CartPose>& poses) override {
    if (rebase) gyro_.rebase(e);
    poses.push_back(gyro_.update(e));
  }
  bool gyro(const GyroSample& g) override { return gyro_.addGyro(g); }
  void counters(NamedCounters& out) const override { out.emplace_back("gyro_bias_ready", gyro_.biasReady() ? 1 : 0); }
  void gauges(NamedCounters& out) const override {
    out.emplace_back("gyro_bias_state", static_cast<int64_t>(gyro_.biasState()));
    out.emplace_back("gyro_bias_nradps", nano(gyro_.biasEstimate()));
  }
  void saveState(StateWriter& w) const override { gyro_.save(w); }
  bool restoreState(StateReader& r) override { return gyro_.restore(r); }

 private:
  GyroOdometry gyro_;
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
