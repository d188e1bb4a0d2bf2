// A fixed-interval Rauch-Tung-Striebel smoother over a linear (or linearised) Kalman filter's history.
// The filter records each step as it runs forward: the transition F that took the previous posterior to this step's
// prior, the prior, and the posterior (after the step's updates; equal to the prior if nothing was measured). After
// the last step, smooth() runs the backward pass and returns every step's smoothed state and covariance:
//   C_k   = P_k|k F_k+1^T P_k+1|k^-1
//   x_k|N = x_k|k + C_k (x_k+1|N - x_k+1|k)
//   P_k|N = P_k|k + C_k (P_k+1|N - P_k+1|k) C_k^T
// The smoothed estimate uses every measurement before and after each instant: no filter lag. For an error-state
// filter, record the full state with continuous (unwrapped) angles so that plain differences are the errors.
// Memory: one step holds 3 N x N matrices and 2 vectors (a 6-state filter at 100 Hz: about 1 MB per 100 s).
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

#include <cstdint>
#include <vector>

namespace mocart {

template <int N>
class RtsSmoother {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;

  struct Smoothed {
    int64_t time_us = 0;
    Vec x;
    Mat P;
  };

  /// One forward step. F: previous posterior -> this prior (ignored for the first step).
  void push(int64_t time_us, const Mat& F, const Vec& x_prior, const Mat& P_prior, const Vec& x_post,
            const Mat& P_post) {
    steps_.push_back(Step{time_us, F, x_prior, P_prior, x_post, P_post});
  }
  /// A step in which nothing was measured: the posterior is the prior.
  void pushPredicted(int64_t time_us, const Mat& F, const Vec& x, const Mat& P) { push(time_us, F, x, P, x, P); }
  /// One more measurement at the last step (a closed path's end constraint, loop_closure.hpp): its posterior replaced.
  void updateLast(const Vec& x_post, const Mat& P_post) {
    if (!steps_.empty()) steps_.back().x_post = x_post, steps_.back().P_post = P_post;
  }
  /// The last step's posterior (nullptr if empty).
  const Vec* lastState() const { return steps_.empty() ? nullptr : &steps_.back().x_post; }
  const Mat* lastCovariance() const { return steps_.empty() ? nullptr : &steps_.back().P_post; }
  size_t size() const { return steps_.size(); }
  bool empty() const { return steps_.empty(); }
  void clear() { steps_.clear(); }

  /// The backward pass over every recorded step, in time order. The last step's result is its filtered estimate.
  std::vector<Smoothed> smooth() const {
    std::vector<Smoothed> out(steps_.size());
    if (steps_.empty()) return out;
    const size_t n = steps_.size();
    out[n - 1] = {steps_[n - 1].time_us, steps_[n - 1].x_post, steps_[n - 1].P_post};
    for (size_t k = n - 1; k-- > 0;) {
      const Step& s = steps_[k];
      const Step& next = steps_[k + 1];
      // C = P_k|k F^T P_k+1|k^-1, via a solve of the symmetric prior (P_prior^T C^T = F P_k|k).
      const Mat C = next.P_prior.transpose().fullPivLu().solve(next.F * s.P_post).transpose();
      out[k].time_us = s.time_us;
      out[k].x = s.x_post + C * (out[k + 1].x - next.x_prior);
      Mat P = s.P_post + C * (out[k + 1].P - next.P_prior) * C.transpose();
      out[k].P = 0.5 * (P + P.transpose());
    }
    return out;
  }

 private:
  struct Step {
    int64_t time_us;
    Mat F;
    Vec x_prior;
    Mat P_prior;
    Vec x_post;
    Mat P_post;
  };
  std::vector<Step> steps_;
};

}  // namespace mocart
