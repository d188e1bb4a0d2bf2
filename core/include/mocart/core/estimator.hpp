// The whole estimator: time-orders the registry's input streams and runs every registered method at once
// (registry.hpp).
// Pure: no bus, no files, no clock. Time comes only from the samples; the same code runs live, offline and in tests.
#pragma once

#include "mocart/core/checkpoint.hpp"
#include "mocart/core/fixed_markers.hpp"
#include "mocart/core/foot_reference.hpp"
#include "mocart/core/fused.hpp"
#include "mocart/core/input_gate.hpp"
#include "mocart/core/method.hpp"
#include "mocart/core/odometry.hpp"
#include "mocart/core/samples.hpp"
#include "mocart/core/vibration.hpp"

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <tuple>
#include <variant>
#include <vector>

namespace mocart {

/// Physical limits beyond which a sample's values are absurd (counted as bad values and not used).
struct InputLimits {
  double max_speed_mps = 10.0;        ///< fastest plausible wheel speed, m/s (a pushed cart: walking or running)
  double max_yaw_rate_radps = 20.0;   ///< fastest plausible yaw rate, rad/s (gyros saturate well below)
  double max_marker_range_m = 100.0;  ///< a marker further than this from the cart origin is not a marker, m
  int rebase_after = 3;               ///< implausible encoder steps in a row that agree with each other: counts rebased
};

/// The inputs the time order waits for by default (InputInfo::expected_by_default).
constexpr std::array<bool, kNumStreams> defaultInputs() {
  std::array<bool, kNumStreams> a{};
  for (int s = 0; s < kNumStreams; ++s) a[s] = kInputs[s].expected_by_default;
  return a;
}

struct EstimatorConfig {
  WheelGeometry wheels;
  GyroBiasConfig gyro_bias;
  GyroCalibration gyro;  ///< the session file's `gyro:` section
  /// What `cart:` and `gyro:` leave unknown (their rolling noise and s.d. keys): every method's, not one filter's.
  OdometryUncertainty uncertainty;
  FootConfig foot;
  FusedConfig fused;             ///< the session file's `estimator.fused:` section
  double stale_timeout_s = 0.5;  ///< an input with nothing newer than this behind the newest input is stale, s
  /// Longest wait of a method for a lagging or lost input of its own before it processes in time order anyway, s;
  /// an input that arrives after its method has passed its instant is used at once (late_processed).
  double reorder_window_s = 0.2;
  /// A stream with a steady rate is taken as complete up to its shortest recent interval after its last message, less
  /// this fraction of that interval (the timing jitter allowed); 1 waits for the next message instead.
  double period_margin = 0.05;
  std::array<bool, kNumStreams> expected = defaultInputs();  ///< inputs to wait for when time-ordering
  Method markers_method = Method::kFused;  ///< pose used to place markers in the world (MARKERS_WORLD)
  InputGateConfig gate;                    ///< which stamps and sequence numbers may enter the time order
  InputLimits limits;                      ///< which values are physically plausible
  /// A checkpoint (live estimator with --checkpoint) is written every this much input time, s.
  double checkpoint_interval_s = 0.2;
  /// A restarted estimator resumes from its checkpoint only if its first input comes at most this long after the
  /// checkpoint's newest input, s (resumeRefusal in checkpoint.hpp).
  double resume_max_gap_s = 30.0;
  FiducialConfig fiducials;      ///< the session file's `fiducials:` (surveyed markers: absolute fixes)
  VibrationConfig vibration;     ///< `estimator.vibration:` (the cameras' shake removed)
  ClosedPathConfig closed_path;  ///< `estimator.closed_path:` (a closed path's end error spread over it, offline)
};

struct WorldMarkers {
  int64_t time_us = 0;
  int64_t frame_number = 0;
  Method method = Method::kGyro;
  CartPose cart;                ///< pose used, at the frame's instant
  std::vector<Marker> markers;  ///< world frame
  int64_t layout_id = 0;        ///< as MocapFrame::layout_id (the source frame's)
};

/// What one input (or a flush) produced, in processing order.
struct EstimatorOutputs {
  std::vector<CartPose> poses;
  std::vector<WorldMarkers> markers;
  /// After a resume, with the first output of each method (and of the markers): how many outputs it missed while
  /// the estimator was down, to be skipped in its channel's sequence numbers before publishing this output's
  /// messages: the inputs of the stream that drives it missed since the checkpoint.
  std::vector<std::pair<Method, int64_t>> seq_skips;
  int64_t markers_seq_skip = 0;
  /// One per mocap frame with a reference marker in view (estimator.vibration; docs/vibration_removal.md), valid or
  /// not; after a resume, the first one's channel skips vibration_seq_skip (the mocap frames missed: at most that
  /// many VIBRATION messages were).
  std::vector<VibrationEstimate> vibration;
  int64_t vibration_seq_skip = 0;
  /// A new session began within these outputs (the input gate's new_session: every input came back at another
  /// time with another numbering): the outputs before these indices are the last of the previous session, those
  /// from them on the new session's first, and every output channel's numbering starts again there.
  struct SessionStart {
    size_t poses = 0, markers = 0, vibration = 0;
  };
  std::optional<SessionStart> session_start;
  bool empty() const { return poses.empty() && markers.empty() && vibration.empty(); }
};

struct EstimatorCounters {
  std::array<int64_t, kNumStreams> received{};
  std::array<int64_t, kNumStreams> processed{};
  /// not newer than the stream's last sample processed by a method using it (lost to that method)
  std::array<int64_t, kNumStreams> out_of_order_dropped{};
  std::array<int64_t, kNumStreams> seq_gaps{};  ///< missing sequence numbers
  /// arrived after a method using it had passed its instant; used by that method then
  std::array<int64_t, kNumStreams> late_processed{};
  std::array<int64_t, kNumStreams> quarantined{};  ///< implausible stamp or numbering, never confirmed
  std::array<int64_t, kNumStreams> restarts{};     ///< new sequence numbering confirmed (sensor restart)
  int64_t time_jumps = 0;                          ///< every input went silent and came back at a new time
  int64_t duplicates = 0;
  int64_t bad_values = 0;       ///< rejected samples (non-finite, absurd, invalid flag, device fault)
  int64_t encoder_rebases = 0;  ///< encoder counts re-based after a confirmed jump (distance across it unknown)
  /// Mocap frames with a vibration reference marker in view; of them, those with a valid shake estimate, and those
  /// it was removed from (estimator.vibration.enabled).
  int64_t vibration_frames = 0, vibration_estimates = 0, vibration_removed = 0;
  int64_t new_sessions = 0;  ///< new sessions recognised by the input gate: every method started from zero
  int64_t total_dropped() const;
};

class Estimator {
 public:
  explicit Estimator(EstimatorConfig c);
  /// Accept one input; returns everything that became processable because of it.
  EstimatorOutputs push(EstimatorInput in);
  /// Process everything still held for time ordering (end of a log or shutdown).
  EstimatorOutputs flush();
  /// After flush() at the end of a recorded session: every method's whole-session poses (EstimationMethod::finish),
  /// in registry order. Offline only; call it once. forEach(n, piece) runs piece(0..n-1), one per method, in any
  /// order or side by side (each writes only its own method's poses; the result is the same either way); by default
  /// in order on the caller's thread.
  using ForEach = std::function<void(size_t n, const std::function<void(size_t)>& piece)>;
  EstimatorOutputs finish(const ForEach& forEach = {});
  /// Every counter, the gate's included.
  EstimatorCounters counters() const;
  /// Every method's own counters, in registry order.
  NamedCounters methodCounters() const;
  /// Every method's current state (EstimationMethod::gauges), in registry order.
  NamedCounters methodGauges() const;
  const EstimatorConfig& config() const { return cfg_; }
  size_t held() const;
  /// True while an input is held back until stream `s` alone reaches its instant (every other input its lane waits
  /// for is there), or while the gate is still establishing the streams. The live estimator reads the gyro lazily
  /// (docs/processes.md, "Reading the bus"): it wakes for a gyro sample only then.
  bool waitingFor(Stream s) const;
  /// The state to resume from after a restart (checkpoint.hpp): inputs' last stamps and numbers, the last encoder
  /// sample, every method's state and last pose. Whatever is held for time ordering is not in it.
  EstimatorState checkpoint() const;
  /// Continue from a checkpoint, on a fresh Estimator before its first input (the caller checks resumeRefusal with
  /// that input). Every method continues from its state; the first output of each after the gap carries seq_skips.
  /// False (the estimator unchanged) if a method's state does not fit.
  bool resume(const EstimatorState& s);
  /// Newest input stamp processed so far (INT64_MIN before the first), us.
  int64_t newestProcessedUs() const;

 private:
  using Key = std::tuple<int64_t, int, int64_t>;  // (time, stream, seq): the processing order
  using Held = std::shared_ptr<const EstimatorInput>;
  // Per input: how far it is complete. A stream is complete up to the time of the last message before its first
  // missing sequence number; messages after a gap wait for it (reordering), or for the window (a real loss). A
  // stream with a steady rate is also known complete a little beyond its last message: no next message comes sooner
  // than its shortest recent interval less estimator.period_margin of it (horizon()).
  struct Completeness {
    int64_t next_seq;                  // first sequence number not yet received
    int64_t complete_us;               // every message up to this instant has arrived
    std::map<int64_t, int64_t> ahead;  // received beyond a gap: seq -> time
    std::array<int64_t, 8> intervals;  // the last intervals between consecutive messages, us (ring)
    int n_intervals;
    int64_t period_us;  // the shortest of them (0 until 4 are known)
    int64_t horizon(double margin) const;
  };
  // The methods that use one set of inputs, time-ordered over those inputs alone: a method never waits for an input
  // it does not use (docs/processes.md, Time order, per method). Each lane sees its inputs in the same order live and
  // offline.
  struct Lane {
    InputSet uses = 0;    // the inputs it is given
    InputSet waits = 0;   // of them, those it waits for (estimator.inputs)
    InputSet counts = 0;  // the inputs whose processed / gap / bad-value counters this lane keeps (one per input)
    std::vector<size_t> methods;  // indices in methods_: their poses are published
    // Private objects whose poses are never published: the gyro pose the cameras' shake is placed with.
    std::vector<std::unique_ptr<EstimationMethod>> helpers;
    bool markers = false;  // places MARKERS_WORLD and publishes VIBRATION (markers_method's lane)
    std::optional<VibrationEstimator> vibration;  // the cameras' shake, with references configured
    Method vibration_method = Method::kGyro;      // whose pose placed the references last
    Method shake_reference = Method::kGyro;       // the method whose pose places them (MethodInfo::shake_reference)
    std::map<Key, Held> queue;
    std::set<Key> restart_keys;  // first samples of a new numbering, still in the queue
    std::array<Completeness, kNumStreams> complete;
    std::array<int64_t, kNumStreams> last_processed_us;
    int64_t released_us;
    std::optional<EncoderSample> last_enc;      // the last encoder sample its methods were given
    std::optional<EncoderSample> rejected_enc;  // last implausible one, and how many agreed in a row
    int rejected_run = 0;
    std::map<Method, CartPose> last_pose;    // each of its methods' latest pose
    std::map<Method, CartPose> helper_pose;  // each helper's
  };
  void buildLanes();
  void startSession(EstimatorOutputs& out);
  void admit(EstimatorInput in, bool restart, EstimatorOutputs& out);
  void release(Lane& l, EstimatorOutputs& out, bool all);
  void processEncoders(Lane& l, const EncoderSample& e, bool restart, EstimatorOutputs& out);
  bool plausibleStep(const EncoderSample& a, const EncoderSample& b) const;
  void process(Lane& l, const EstimatorInput& in, bool restart, EstimatorOutputs& out);
  void processMocap(Lane& l, const MocapFrame& frame, EstimatorOutputs& out);
  int32_t staleBits(const Lane& l, int64_t now_us) const;
  void emitPoses(Lane& l, int32_t stale, EstimatorOutputs& out);
  CartPose poseAt(const Lane& l, Method m, int64_t t_us) const;
  static void markArrived(Completeness& c, int64_t seq, int64_t t);
  static void skipGapsUpTo(Lane& l, int64_t t);
  int64_t missedSince(int s) const;

  EstimatorConfig cfg_;
  InputGate<EstimatorInput, kNumStreams> gate_;
  std::vector<InputGate<EstimatorInput, kNumStreams>::Admitted> admitted_;
  std::vector<std::unique_ptr<EstimationMethod>> methods_;  // one per registry row with a factory
  std::vector<const char*> method_names_;                   // their rows' names
  std::vector<Lane> lanes_;
  // After resume(): the checkpoint's last sequence number per input, and what has not produced output since.
  std::array<int64_t, kNumStreams> resume_seq_{};
  std::set<Method> skip_pending_;
  bool markers_skip_pending_ = false;
  // VIBRATION's seq skip after a resume, held for its first message (the shake estimate is not checkpointed).
  bool vibration_skip_pending_ = false;
  int64_t vibration_skip_ = 0;
  int cur_stream_ = 0;                         // the input being processed
  int64_t cur_seq_ = 0;                        // and its sequence number
  std::array<int64_t, kNumStreams> last_seq_;  // per input: the last processed sequence number (gap counting)
  int64_t newest_us_;
  std::vector<CartPose> produced_;  // scratch: what the methods produced for one input
  std::vector<CartPose> helped_;    // scratch: what the helpers produced
  EstimatorCounters counters_;
};

}  // namespace mocart
