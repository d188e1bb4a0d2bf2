#include "mocart/core/estimator.hpp"

#include "mocart/core/geometry.hpp"

#include <cmath>
#include <limits>

namespace mocart {

namespace {
constexpr int64_t kNever = std::numeric_limits<int64_t>::min();

template <class T>
Stream streamOf(const T&);
template <>
Stream streamOf(const EncoderSample&) { return Stream::kEncoders; }
template <>
Stream streamOf(const GyroSample&) { return Stream::kGyro; }
template <>
Stream streamOf(const MocapFrame&) { return Stream::kMocap; }

Stream streamOf(const EstimatorInput& in) {
  return std::visit([](const auto& s) { return streamOf(s); }, in);
}
int64_t timeOf(const EstimatorInput& in) {
  return std::visit([](const auto& s) { return s.time_us; }, in);
}
int64_t seqOf(const EstimatorInput& in) {
  return std::visit([](const auto& s) { return s.seq; }, in);
}
}  // namespace

const char* methodName(Method m) {
  switch (m) {
    case Method::kFoot: return "foot";
    case Method::kFootRaw: return "foot_raw";
    case Method::kOdom: return "odom";
    case Method::kGyro: return "gyro";
  }
  return "unknown";
}

const char* streamName(Stream s) {
  switch (s) {
    case Stream::kEncoders: return "encoders";
    case Stream::kGyro: return "gyro";
    case Stream::kMocap: return "mocap";
  }
  return "unknown";
}

int64_t EstimatorCounters::total_dropped() const {
  int64_t n = duplicates;
  for (int64_t v : out_of_order_dropped) n += v;
  return n;
}

Estimator::Estimator(EstimatorConfig c)
    : cfg_(std::move(c)), odom_(cfg_.wheels), gyro_(cfg_.wheels, cfg_.gyro_bias), foot_(cfg_.foot) {
  complete_.fill(Completeness{kNever, kNever, {}});
  last_processed_us_.fill(kNever);
  last_seq_.fill(kNever);
  newest_us_ = kNever;
  released_us_ = kNever;
  last_odom_.method = Method::kOdom;
  last_gyro_.method = Method::kGyro;
  last_foot_.method = Method::kFoot;
  last_foot_raw_.method = Method::kFootRaw;
}

EstimatorOutputs Estimator::push(EstimatorInput in) {
  EstimatorOutputs out;
  const int s = static_cast<int>(streamOf(in));
  const int64_t t = timeOf(in);
  ++counters_.received[s];
  if (t <= last_processed_us_[s]) {
    // Not newer than what this stream already gave: a duplicate or an out-of-order sample. Cumulative encoder
    // counts lose nothing by this; a gyro or mocap sample is lost and counted.
    ++counters_.out_of_order_dropped[s];
    return out;
  }
  const Key key{t, s, seqOf(in)};
  if (queue_.count(key)) {
    ++counters_.duplicates;
    return out;
  }
  markArrived(s, seqOf(in), t);
  if (t > newest_us_) newest_us_ = t;
  if (t < released_us_) {
    // Behind the time order but newer than its own stream: process now rather than lose it.
    ++counters_.late_processed[s];
    process(in, out);
    return out;
  }
  queue_.emplace(key, std::move(in));
  release(out, false);
  return out;
}

EstimatorOutputs Estimator::flush() {
  EstimatorOutputs out;
  release(out, true);
  return out;
}

void Estimator::markArrived(int s, int64_t seq, int64_t t) {
  Completeness& c = complete_[s];
  if (c.next_seq == kNever || seq == c.next_seq) {
    c.next_seq = seq + 1;
    c.complete_us = std::max(c.complete_us, t);
    for (auto it = c.ahead.find(c.next_seq); it != c.ahead.end(); it = c.ahead.find(c.next_seq)) {
      c.complete_us = std::max(c.complete_us, it->second);
      c.ahead.erase(it);
      ++c.next_seq;
    }
  } else if (seq > c.next_seq) {
    c.ahead[seq] = t;
  }
}

void Estimator::skipGapsUpTo(int64_t t) {
  // The window gave up waiting at instant t: sequence numbers still missing before it are lost.
  for (Completeness& c : complete_) {
    while (!c.ahead.empty() && c.ahead.begin()->second <= t) {
      const auto it = c.ahead.begin();
      c.next_seq = it->first + 1;
      c.complete_us = std::max(c.complete_us, it->second);
      c.ahead.erase(it);
      for (auto nx = c.ahead.find(c.next_seq); nx != c.ahead.end(); nx = c.ahead.find(c.next_seq)) {
        c.complete_us = std::max(c.complete_us, nx->second);
        c.ahead.erase(nx);
        ++c.next_seq;
      }
    }
  }
}

void Estimator::release(EstimatorOutputs& out, bool all) {
  const int64_t window_us = static_cast<int64_t>(cfg_.reorder_window_s * 1e6);
  while (!queue_.empty()) {
    auto it = queue_.begin();
    const int64_t t = std::get<0>(it->first);
    // In time order once every expected input is complete up to this instant.
    bool ready = true;
    for (int s = 0; s < kNumStreams; ++s) {
      if (cfg_.expected[s] && complete_[s].complete_us < t) ready = false;
    }
    if (!ready && (all || newest_us_ - t > window_us)) {
      ready = true;
      skipGapsUpTo(t);
    }
    if (!ready) break;
    EstimatorInput in = std::move(it->second);
    queue_.erase(it);
    released_us_ = std::max(released_us_, t);
    process(in, out);
  }
}

int32_t Estimator::staleBits(int64_t now_us) const {
  const int64_t timeout = static_cast<int64_t>(cfg_.stale_timeout_s * 1e6);
  const int32_t bits[kNumStreams] = {kStaleGyro, kStaleEncoders, kStaleMocap};
  int32_t out = 0;
  for (int s = 0; s < kNumStreams; ++s) {
    if (!cfg_.expected[s]) continue;
    if (last_processed_us_[s] == kNever || now_us - last_processed_us_[s] > timeout) out |= bits[s];
  }
  return out;
}

CartPose Estimator::poseAt(Method m, int64_t t_us) const {
  const CartPose& p = m == Method::kOdom ? last_odom_ : m == Method::kGyro ? last_gyro_
                      : m == Method::kFoot ? last_foot_ : last_foot_raw_;
  // Carry the last pose to the requested instant with its own speed and yaw rate (at most one input period).
  CartPose q = p;
  const double dt = static_cast<double>(t_us - p.time_us) * 1e-6;
  if (p.valid && dt > 0.0 && dt < cfg_.stale_timeout_s) {
    const double mid = p.yaw_rad + 0.5 * p.yaw_rate_radps * dt;
    q.x_m += p.forward_speed_mps * dt * std::cos(mid);
    q.y_m += p.forward_speed_mps * dt * std::sin(mid);
    q.yaw_rad += p.yaw_rate_radps * dt;
    q.distance_m += p.forward_speed_mps * dt;
  }
  q.time_us = t_us;
  return q;
}

void Estimator::process(const EstimatorInput& in, EstimatorOutputs& out) {
  const int s = static_cast<int>(streamOf(in));
  const int64_t t = timeOf(in);
  const int64_t seq = seqOf(in);
  if (last_seq_[s] != kNever && seq > last_seq_[s] + 1) counters_.seq_gaps[s] += seq - last_seq_[s] - 1;
  if (seq > last_seq_[s]) last_seq_[s] = seq;
  if (t > last_processed_us_[s]) last_processed_us_[s] = t;
  ++counters_.processed[s];

  if (const auto* e = std::get_if<EncoderSample>(&in)) {
    if (e->flags & 3) {  // a counter fault: its counts cannot be trusted
      ++counters_.bad_values;
      return;
    }
    const int32_t stale = staleBits(t);
    if (auto p = odom_.update(*e)) {
      p->stale_inputs = stale;
      last_odom_ = *p;
      out.poses.push_back(*p);
    }
    if (auto p = gyro_.update(*e)) {
      p->stale_inputs = stale;
      last_gyro_ = *p;
      out.poses.push_back(*p);
    }
  } else if (const auto* g = std::get_if<GyroSample>(&in)) {
    if (!gyro_.addGyro(*g)) ++counters_.bad_values;
  } else if (const auto* f = std::get_if<MocapFrame>(&in)) {
    for (const Marker& m : f->markers) {
      if (m.visible && !m.p_m.allFinite()) ++counters_.bad_values;
    }
    foot_.update(*f);
    const int32_t stale = staleBits(t);
    CartPose fp = foot_.filteredPose();
    CartPose rp = foot_.rawPose();
    fp.stale_inputs = rp.stale_inputs = stale;
    last_foot_ = fp;
    last_foot_raw_ = rp;
    out.poses.push_back(fp);
    out.poses.push_back(rp);

    WorldMarkers wm;
    wm.time_us = t;
    wm.frame_number = f->frame_number;
    wm.method = cfg_.markers_method;
    wm.cart = poseAt(cfg_.markers_method, t);
    wm.cart.stale_inputs = stale;
    wm.markers.reserve(f->markers.size());
    for (const Marker& m : f->markers) {
      Marker w = m;
      if (m.visible && m.p_m.allFinite()) {
        w.p_m = cartToWorld(wm.cart.x_m, wm.cart.y_m, wm.cart.yaw_rad, m.p_m);
      } else {
        w.visible = false;
        w.p_m = Eigen::Vector3d::Constant(kNaN);
      }
      wm.markers.push_back(std::move(w));
    }
    out.markers.push_back(std::move(wm));
  }
}

}  // namespace mocart
