// The one conversion layer between core's plain structs and the generated LCM types.
#pragma once

#include "mocart/core/estimator.hpp"
#include "mocart/core/samples.hpp"
#include "mocart/sim/scenario.hpp"
#include "mocart/wire.hpp"

#include <mocart/cart_pose_t.hpp>
#include <mocart/encoders_t.hpp>
#include <mocart/ground_truth_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/markers_world_t.hpp>
#include <mocart/mocap_frame_t.hpp>
#include <mocart/vibration_t.hpp>

#include <cstdint>
#include <exception>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mocart {

/// A device sample as a driver decodes it: the core sample (time_us: the measurement instant on the host clock) plus
/// the device's own clock and the host receive time of the bytes that carried it, both in us. In the messages these
/// are device_utime and recv_utime; a simulated sample has neither, so both are its time_us.
template <class Sample>
struct Stamped {
  Sample sample;
  int64_t device_utime = 0;
  int64_t recv_utime = 0;
};
using StampedEncoders = Stamped<EncoderSample>;
using StampedGyro = Stamped<GyroSample>;
using StampedMocap = Stamped<MocapFrame>;
/// A simulated sample: device and receive time are the sample's time.
template <class Sample>
Stamped<Sample> unstamped(const Sample& s) {
  return {s, s.time_us, s.time_us};
}

EncoderSample fromLcm(const encoders_t& m);
GyroSample fromLcm(const gyro_t& m);
MocapFrame fromLcm(const mocap_frame_t& m);
CartPose fromLcm(const cart_pose_t& m);
Marker fromLcm(const marker_t& m);
/// cart: the pose the markers were placed with (x, y, yaw; method and time_us the message's; the rest default).
WorldMarkers fromLcm(const markers_world_t& m);
sim::TruthSample fromLcm(const ground_truth_t& m);

encoders_t toLcm(const StampedEncoders& s);
gyro_t toLcm(const StampedGyro& s);
mocap_frame_t toLcm(const StampedMocap& f);
encoders_t toLcm(const EncoderSample& s);  ///< toLcm(unstamped(s))
gyro_t toLcm(const GyroSample& s);
mocap_frame_t toLcm(const MocapFrame& f);
cart_pose_t toLcm(const CartPose& p, int64_t seq);
markers_world_t toLcm(const WorldMarkers& w, int64_t seq);
vibration_t toLcm(const VibrationEstimate& v, int64_t seq);
ground_truth_t toLcm(const sim::TruthSample& t);
marker_t toLcm(const Marker& m);

/// Channel of a method's pose (its registry row).
const char* poseChannel(Method m);

/// Encode any generated LCM type into its wire bytes. lcm-gen sizes a string by size() but writes it up to its first
/// NUL (strlen), so a string with an embedded NUL (a device label, say) is cut there: the buffer is trimmed to what
/// was written, so the bytes are always one well-formed message (with the cut string).
template <class T>
void encodeInto(const T& msg, std::vector<uint8_t>& buf) {
  buf.resize(static_cast<size_t>(msg.getEncodedSize()));
  const int n = msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
  buf.resize(n > 0 ? static_cast<size_t>(n) : 0);
}
/// encode() into a buffer kept by the caller, which keeps its capacity: no allocation per message (the hot paths).
template <class T>
std::vector<uint8_t> encode(const T& msg) {
  std::vector<uint8_t> buf;
  encodeInto(msg, buf);
  return buf;
}
/// Decode wire bytes; nullopt if they are not exactly one well-formed message of this type (wire::check: wrong
/// fingerprint, truncated, a count beyond the type's limit, a bad string length, trailing bytes). The check runs
/// before the generated decoder, which trusts lengths; nothing the decoder throws escapes. why, if given, receives
/// the reason.
/// decode() into a message kept by the caller, whose arrays and strings keep their capacity (the generated decoder
/// resizes and assigns every field): no allocation per message once the sizes have been seen. False, msg in an
/// unspecified state, if the bytes are not one well-formed message.
template <class T>
bool decodeInto(const void* data, size_t len, T& msg, std::string* why = nullptr) {
  if (auto bad = wire::check<T>(data, len)) {
    if (why) *why = std::move(*bad);
    return false;
  }
  try {
    if (msg.decode(data, 0, static_cast<int>(len)) < 0) {
      if (why) *why = "the generated decoder rejected the message";
      return false;
    }
    return true;
  } catch (const std::exception& e) {
    if (why) *why = std::string("the generated decoder threw: ") + e.what();
    return false;
  }
}
template <class T>
std::optional<T> decode(const void* data, size_t len, std::string* why = nullptr) {
  T msg{};
  if (!decodeInto(data, len, msg, why)) return std::nullopt;
  return msg;
}

/// A message of an estimator input (registry.hpp's kInputs) decoded into its sample; nullopt if the bytes are not
/// exactly one well-formed message of the input's type.
std::optional<EstimatorInput> decodeInput(Stream s, const void* data, size_t len);
/// A MOCAP message into a frame kept by the caller (its markers and labels keep their capacity; a label equal to the
/// one already in its place is not copied); false, out in an unspecified state, if the bytes are not one well-formed
/// mocap_frame_t (decodeInto's rules). The frame fromLcm(decode<mocap_frame_t>(...)) gives, read straight from the
/// bytes in one pass; decodeInput(Stream::kMocap, ...) uses it.
bool decodeMocapInto(const void* data, size_t len, MocapFrame& out);

/// The bytes encodeInto(toLcm(w, seq), buf) gives, written straight from w into buf (kept by the caller): no
/// markers_world_t and no copy of a label in between. Every MARKERS_WORLD* message is encoded with it.
void encodeMarkersWorld(const WorldMarkers& w, int64_t seq, std::vector<uint8_t>& buf);

}  // namespace mocart
