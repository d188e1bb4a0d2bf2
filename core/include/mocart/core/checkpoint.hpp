// The estimator's checkpoint: the state a restarted estimator resumes the session from (docs/processes.md,
// Estimator). Pure: bytes in, bytes out; the file lives in estimator/ (checkpoint_file.hpp).
//
// Bytes: "MCKP", version (u32 LE), payload length (u64 LE), payload, CRC-32 (IEEE, u32 LE) of everything before it.
#pragma once

#include "mocart/core/registry.hpp"
#include "mocart/core/samples.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mocart {

/// Version of the byte layout; a file of another version is refused (the estimator starts fresh). 2: the fused
/// filter's 9 states (with the foot speed's and the encoder heading's scale errors).
constexpr uint32_t kCheckpointVersion = 2;

/// What core's Estimator needs to continue (Estimator::checkpoint / resume).
struct EstimatorState {
  int64_t newest_us = 0;                                 ///< newest input stamp seen, us
  int64_t released_us = 0;                               ///< how far the time order had processed, us
  std::array<int64_t, kNumStreams> last_processed_us{};  ///< per input: stamp of the last processed sample, us
  std::array<int64_t, kNumStreams> last_seq{};           ///< per input: its sequence number (INT64_MIN: none)
  std::optional<EncoderSample> last_enc;                 ///< the last encoder sample the methods were given
  std::vector<CartPose> last_poses;                      ///< each method's latest pose
  /// Each method object's own state (EstimationMethod::saveState), by the name of its registry row.
  std::vector<std::pair<std::string, std::vector<uint8_t>>> methods;
};

struct Checkpoint {
  /// Written at a clean stop: the session ended, a new start never resumes from it.
  bool closed = false;
  EstimatorState estimator;
  /// Each output channel's next sequence number (EstimatorNode).
  std::vector<std::pair<std::string, int64_t>> output_seq;
  /// Resumes so far in this session (STATUS counter `resumes`).
  int64_t resumes = 0;
};

/// CRC-32 (IEEE 802.3, reflected, as zlib's crc32).
uint32_t crc32(const uint8_t* p, size_t n);

std::vector<uint8_t> encodeCheckpoint(const Checkpoint& c);

struct DecodedCheckpoint {
  std::optional<Checkpoint> checkpoint;
  std::string error;  ///< why there is none: truncated, bad magic, wrong version, checksum, malformed
};
DecodedCheckpoint decodeCheckpoint(const uint8_t* p, size_t n);
inline DecodedCheckpoint decodeCheckpoint(const std::vector<uint8_t>& b) {
  return decodeCheckpoint(b.data(), b.size());
}

/// Does the first input after a restart continue the checkpointed session? It does when its sequence number is
/// larger than the last one its stream gave before the checkpoint (same numbering: not a restarted sensor) and its
/// stamp is newer than that stream's last one and at most max_gap_s after the checkpoint's newest input. Returns
/// the empty string if so, else why not (for the log).
std::string resumeRefusal(const EstimatorState& s, Stream stream, int64_t seq, int64_t time_us, double max_gap_s);

}  // namespace mocart
