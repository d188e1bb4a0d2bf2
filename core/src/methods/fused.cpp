// The fused method (core/fused.hpp) as the estimator drives it: its filtered poses live, its smoothed ones in finish().
#include "mocart/core/fused.hpp"
#include "mocart/core/estimator.hpp"
#include "mocart/core/loop_closure.hpp"
#include "mocart/core/method.hpp"

#include <algorithm>
#include <cmath>

namespace mocart {

namespace {

class FusedMethod : public EstimationMethod {
 public:
  explicit FusedMethod(const EstimatorConfig& c)
      : filter_(c.wheels, c.gyro, c.uncertainty, c.fused, c.foot), closed_cfg_(c.closed_path) {
    filter_.setFiducials(c.fiducials);
  }
  void encoders(const EncoderSample& e, bool rebase, std::vector<CartPose>& poses) override {
    poses.push_back(filter_.update(e, rebase));
  }
  bool gyro(const GyroSample& g) override { return filter_.addGyro(g); }
  void mocap(const MocapFrame& f, std::vector<CartPose>& poses) override { (void)poses, filter_.addMocap(f); }
  void finish(std::vector<CartPose>& poses) override {
    std::vector<CartPose> s = filter_.smoothed();
    poses.insert(poses.end(), s.begin(), s.end());
    // A closed path: the smoother again with the end constraint at the last step (fused_closed, loop_closure.hpp).
    closed_.finished = true;
    if (resumed_ || s.empty()) return;  // the history is not the whole session from its start
    closed_.end = trackEnd(s);
    closed_.decision = decideClosedPath(closed_cfg_, closed_.end);
    if (!closed_.decision.closed) return;
    const EndConstraint ec =
        endConstraint(closed_cfg_, s.front(), filter_.state()(kFyaw), filter_.covariance()(kFyaw, kFyaw));
    closed_.heading = ec.heading;
    const std::vector<CartPose> c = filter_.closedSmoothed(ec);
    closed_.poses = static_cast<int64_t>(c.size());
    poses.insert(poses.end(), c.begin(), c.end());
  }
  void counters(NamedCounters& out) const override {
    const FusedCounters& c = filter_.counters();
    out.emplace_back("fused_zupt_updates", c.zupt_updates);
    out.emplace_back("fused_stops", c.stops);
    out.emplace_back("fused_heading_updates", c.heading_updates);
    out.emplace_back("fused_foot_updates", c.foot_updates);
    out.emplace_back("fused_bias_known", filter_.biasKnown() ? 1 : 0);
    out.emplace_back("fused_fiducial_fixes", c.fiducial_fixes);
    out.emplace_back("fused_fiducial_outliers", c.fiducial_outliers);
    out.emplace_back("fused_fiducial_unseeable", c.fiducial_unseeable);
    out.emplace_back("fused_fiducial_late", c.fiducial_late);
    out.emplace_back("fused_fiducial_recoveries", c.fiducial_recoveries);
    appendClosedPathCounters("fused", closed_, out);
  }
  void gauges(NamedCounters& out) const override {
    const auto nano = [](double v) { return std::isfinite(v) ? static_cast<int64_t>(std::llround(v * 1e9)) : 0; };
    out.emplace_back("fused_bias_nradps", nano(filter_.state()(kFbias)));
    out.emplace_back("fused_bias_sd_nradps", nano(std::sqrt(std::max(0.0, filter_.covariance()(kFbias, kFbias)))));
  }
  void saveState(StateWriter& w) const override { filter_.save(w); }
  bool restoreState(StateReader& r) override {
    resumed_ = true;
    return filter_.restore(r);
  }

 private:
  FusedFilter filter_;
  ClosedPathConfig closed_cfg_;
  ClosedPathOutcome closed_;
  bool resumed_ = false;
};

}  // namespace

std::unique_ptr<EstimationMethod> makeFusedMethod(const EstimatorConfig& c) { return std::make_unique<FusedMethod>(c); }

}  // namespace mocart
