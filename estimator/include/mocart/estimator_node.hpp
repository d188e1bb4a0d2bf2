// The estimator between bus bytes and core: decode sensor messages, run core's Estimator, encode its outputs.
// The live process (mocart-estimator) and the offline tool (mocart-offline) both drive exactly this class, so
// they produce identical poses from identical input sequences.
#pragma once

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/core/estimator.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace mocart {

class EstimatorNode {
 public:
  /// Called for every output message, in order: channel, encoded bytes, the message's utime.
  using Publish = std::function<void(const std::string& channel, const std::vector<uint8_t>& bytes, int64_t utime)>;

  EstimatorNode(EstimatorConfig cfg, Publish publish);
  /// One bus message. Non-sensor channels are ignored (returns true). Returns false if it could not be decoded.
  bool handle(std::string_view channel, const void* data, size_t len);
  /// handle() in two halves, which may run on two threads (mocart-offline decodes ahead), each half's calls in the
  /// messages' order. decode: the inputs one message makes, appended to out (none for a non-sensor channel, a layout
  /// or a frame held for its layout; the held frames when their layout comes); false if it does not decode. It
  /// touches only the mocap channel's state and the handled and decode-error counts (read those after both halves
  /// are done). pushDecoded: one message's inputs to the estimator, in order (lastInputs() then lists them).
  bool decode(std::string_view channel, const void* data, size_t len, std::vector<EstimatorInput>& out);
  void pushDecoded(std::vector<EstimatorInput>& inputs);
  /// pushDecoded in two halves too, for a caller that publishes on another thread (mocart-offline): estimateDecoded
  /// gives each input's outputs to keep(outputs) instead of publishing them (outputs that publish nothing are not
  /// given), and emit publishes them later, in the order kept. estimateDecoded touches only the estimator (and
  /// lastInputs()), emit only the publishing half (the channels' numbering, the layouts sent, published()). Not with a
  /// checkpoint armed (resuming renumbers the channels).
  void estimateDecoded(std::vector<EstimatorInput>& inputs, const std::function<void(EstimatorOutputs&&)>& keep);
  void emit(const EstimatorOutputs& out);
  /// Process everything still held for time ordering.
  void flush();
  /// After flush() at the end of a recorded session: publish every method's whole-session (smoothed) poses, and
  /// return them (mocart-offline places MARKERS_WORLD_SMOOTHED with them). forEach: Estimator::finish's.
  EstimatorOutputs finish(const Estimator::ForEach& forEach = {});

  int64_t handled() const { return handled_; }
  /// (utime, seq) of the last sensor message decoded, (0, -1) if it could not be decoded or made no input (a layout).
  std::pair<int64_t, int64_t> lastInput() const { return last_input_; }
  /// (utime, seq) of every input the last handle() gave the estimator, in order: one for a sensor message, none for
  /// a layout or a frame held for its layout, the held frames when their layout came (compact_markers.hpp).
  const std::vector<std::pair<int64_t, int64_t>>& lastInputs() const { return last_inputs_; }
  /// The mocap input in either form (MOCAP, or MOCAP_POINTS with MOCAP_LAYOUT).
  const compact::MarkerChannel& mocapChannel() const { return mocap_; }
  int64_t decodeErrors() const { return decode_errors_; }
  int64_t published() const { return published_; }
  const Estimator& estimator() const { return est_; }
  /// Every counter by name, for STATUS and end-of-run reports.
  std::vector<std::pair<std::string, int64_t>> counters() const;
  /// STATUS's totals: inputs dropped (out of order, over every input, and duplicates) and sequence gaps over every
  /// input.
  struct Losses {
    int64_t drops = 0, seq_gaps = 0;
  };
  Losses losses() const;
  /// The methods' current state for STATUS (stance foot, gyro bias: EstimationMethod::gauges); not counts.
  std::vector<std::pair<std::string, int64_t>> gauges() const { return est_.methodGauges(); }

  // ---- Checkpoint and resume (docs/processes.md, Estimator).
  /// The session so far: the estimator's state, each output channel's next seq, the resumes counted.
  Checkpoint checkpoint() const;
  /// A checkpoint found at start: resumed at the first sensor message if it continues its session (resumeRefusal)
  /// and is not closed; otherwise the estimator starts fresh and resumeNote() says why.
  void armResume(Checkpoint c);
  /// Input time has advanced by estimator.checkpoint_interval_s since the last markCheckpointed() (or the start).
  bool checkpointDue() const;
  void markCheckpointed() { checkpointed_us_ = est_.newestProcessedUs(); }
  void countCheckpointWritten() { ++checkpoints_written_; }
  void countCheckpointError() { ++checkpoint_errors_; }
  /// Whether the armed checkpoint was decided on (resumed or refused), and the log line saying which and why.
  /// Cleared by takeResumeNote().
  std::string takeResumeNote() { return std::exchange(resume_note_, std::string()); }
  bool resumed() const { return resumed_; }
  int64_t resumeGapUs() const { return resume_gap_us_; }

 private:
  /// Publishes the outputs from one set of indices (poses, markers, vibration) up to another.
  void emitRange(const EstimatorOutputs& out, EstimatorOutputs::SessionStart from, EstimatorOutputs::SessionStart to);
  void decideResume(Stream stream, int64_t seq, int64_t time_us);
  void push(EstimatorInput in);
  EstimatorOutputs estimate(EstimatorInput in);
  bool decode(const InputInfo& input, std::string_view channel, const void* data, size_t len,
              std::vector<EstimatorInput>& out);
  /// The channel's entry in seq_ (name, next seq), created at 0 the first time; channel is a registry or channels.hpp
  /// constant, compared by pointer first.
  std::map<std::string, int64_t>::iterator output(const char* channel);

  EstimatorConfig cfg_;
  Estimator est_;
  Publish publish_;
  std::map<std::string, int64_t> seq_;  ///< every output channel's next seq (the checkpoint's output_seq)
  std::vector<std::pair<const char*, std::map<std::string, int64_t>::iterator>> outputs_;  ///< cache into seq_
  int64_t seq_gen_ = 0, outputs_gen_ = 0;  ///< seq_ rebuilt (a resume): outputs_ is stale
  std::vector<uint8_t> bytes_;             ///< every output message is encoded here (publish_ copies or sends it)
  std::pair<int64_t, int64_t> last_input_{0, -1};
  std::vector<std::pair<int64_t, int64_t>> last_inputs_;
  std::vector<EstimatorInput> decoded_;  ///< handle()'s, reused
  compact::MarkerChannel mocap_{channels::kMocap};
  compact::MarkerChannelWriter markers_{channels::kMarkersWorld};
  int64_t handled_ = 0, decode_errors_ = 0, published_ = 0;
  std::optional<Checkpoint> armed_;
  std::string resume_note_;
  bool resumed_ = false;
  int64_t resumes_ = 0, resume_gap_us_ = 0, checkpoints_written_ = 0, checkpoint_errors_ = 0;
  int64_t checkpointed_us_;
};

}  // namespace mocart
