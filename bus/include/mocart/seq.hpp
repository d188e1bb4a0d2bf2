// Sequence numbers of mocart messages, read straight from the encoded bytes: every mocart type that carries a
// per-channel sequence number encodes (fingerprint, utime, seq) first, so seq is the big-endian int64 at byte
// offset 16 and utime the one at offset 8. Used by mocart-record (gaps on arrival), mocart-loginfo (gaps in a log)
// and mocart-offline's account of the inputs (their consistent chain: io/stream_chain.hpp).
#pragma once

#include "mocart/core/bytes.hpp"

#include <cstddef>
#include <cstdint>

namespace mocart {

/// True if the LCM fingerprint (the first 8 bytes of an encoded message) is the type of one of the channel table's
/// numbered channels (channels::Info::numbered: encoders_t, gyro_t, mocap_frame_t, cart_pose_t, markers_world_t,
/// ground_truth_t, raw_bytes_t), which carry a per-channel sequence number at offset 16.
bool typeCarriesSeq(uint64_t fingerprint);
/// The message's LCM type fingerprint (its first 8 bytes), 0 if it is too short to have one.
inline uint64_t messageFingerprint(const uint8_t* data, size_t size) { return size >= 8 ? be64(data) : 0; }
/// The message's own time (utime, us: the int64 at offset 8 of every numbered type), or INT64_MIN if its type carries
/// no sequence number (or it is too short).
inline int64_t messageUtime(const uint8_t* data, size_t size) {
  if (size < 24 || !typeCarriesSeq(be64(data))) return INT64_MIN;
  return static_cast<int64_t>(be64(data + 8));
}
/// The message's sequence number, or -1 if its type carries none (or it is too short).
inline int64_t messageSeq(const uint8_t* data, size_t size) {
  if (size < 24 || !typeCarriesSeq(be64(data))) return -1;
  return static_cast<int64_t>(be64(data + 16));
}

}  // namespace mocart
