// Wire-layout check of mocart's LCM messages, run on the bytes BEFORE a generated decoder sees them.
//
// lcm-gen's C++ decoders trust the lengths in the message: a string length of 0 or INT32_MIN makes them throw or
// read out of bounds, and an array count is resized before any check (50 M markers claimed in 99 bytes allocate
// 3.5 GB). checkWire() walks the bytes with a small description of each type's layout and rejects, with a reason,
// anything that is not exactly one well-formed message: wrong fingerprint, a fixed field missing, an array count
// negative or above the type's stated limit, a string whose length (LCM counts the trailing NUL) is < 1, runs past
// the bytes received, whose last byte is not NUL or that has a NUL before it (LCM writes strings with strlen), or
// bytes left over after the last field. It allocates nothing
// that depends on the input. mocart::decode<T> (convert.hpp) calls it first, so every user goes through it.
//
// LCM wire format: 8-byte big-endian fingerprint, then the fields in declaration order, big-endian: int8/boolean/byte
// 1 byte, int16 2, int32/float 4, int64/double 8; string = int32 length including the NUL, the bytes, the NUL;
// an array is its element repeated count times; a nested type is its fields, without a fingerprint of its own.
//
// Adding a type: one line in MOCART_WIRE_TYPES below and its layout in wire.cpp (one builder line per field, in the
// .lcm file's order). A unit test compares every layout with its .lcm file and with the generated encoder.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace mocart {

// Every LCM type of package mocart that has a wire layout. X(type).
#define MOCART_WIRE_TYPES(X) \
  X(encoders_t)              \
  X(gyro_t)                  \
  X(marker_t)                \
  X(mocap_frame_t)           \
  X(cart_pose_t)             \
  X(markers_world_t)         \
  X(marker_layout_t)         \
  X(mocap_points_t)          \
  X(markers_world_points_t)  \
  X(vibration_t)             \
  X(ground_truth_t)          \
  X(session_info_t)          \
  X(cart_session_t)          \
  X(log_metadata_t)          \
  X(log_source_t)            \
  X(log_chunk_t)             \
  X(recorder_status_t)       \
  X(status_t)                \
  X(estimator_ack_t)         \
  X(raw_bytes_t)             \
  X(clock_ping_t)            \
  X(clock_pong_t)

#define MOCART_WIRE_FORWARD(T) class T;
MOCART_WIRE_TYPES(MOCART_WIRE_FORWARD)
#undef MOCART_WIRE_FORWARD

namespace wire {

/// Stated limits (also in lcmtypes/README.md). A marker with an empty label is 38 bytes on the wire, so 4096
/// markers (156 kB) is far beyond the 65 kB single-datagram budget; anything larger is corrupt, not a big frame.
constexpr int32_t kMaxMarkers = 4096;
constexpr int32_t kMaxRawBytes = 64 * 1024;
/// A log chunk's packed body (log_chunk_t.num_bytes): mocart's writers close a chunk at 256 KiB of events.
constexpr int32_t kMaxChunkBytes = 16 * 1024 * 1024;
constexpr int32_t kMaxCounters = 1024;
/// Longest string (without its NUL) in any field: a 64 KiB message cannot hold more.
constexpr int32_t kMaxString = 64 * 1024;

enum class Kind : uint8_t { kI8, kI16, kI32, kI64, kF32, kF64, kBool, kByte, kString, kStruct };

struct Layout;

/// One field of a type. count_field >= 0: a variable-length array whose count is that (earlier, int32) field;
/// else fixed_count elements (1 for a scalar).
struct Field {
  Kind kind;
  std::string name;
  int fixed_count = 1;
  int count_field = -1;
  int32_t max_count = 0;           ///< for an int32 that is some array's count: the largest value accepted
  const Layout* nested = nullptr;  ///< kStruct
};

/// The layout of one type, written like the .lcm file:
///   Layout("marker_t").str("label").i32("id").f64("x_m")...
///   .count("num_markers", kMaxMarkers).array("markers", "num_markers", markerLayout)
struct Layout {
  explicit Layout(std::string type_name) : name(std::move(type_name)) {}
  Layout& i8(const std::string& n, int fixed = 1) { return add(Kind::kI8, n, fixed); }
  Layout& i16(const std::string& n, int fixed = 1) { return add(Kind::kI16, n, fixed); }
  Layout& i32(const std::string& n, int fixed = 1) { return add(Kind::kI32, n, fixed); }
  Layout& i64(const std::string& n, int fixed = 1) { return add(Kind::kI64, n, fixed); }
  Layout& f32(const std::string& n, int fixed = 1) { return add(Kind::kF32, n, fixed); }
  Layout& f64(const std::string& n, int fixed = 1) { return add(Kind::kF64, n, fixed); }
  Layout& boolean(const std::string& n, int fixed = 1) { return add(Kind::kBool, n, fixed); }
  Layout& byte(const std::string& n, int fixed = 1) { return add(Kind::kByte, n, fixed); }
  Layout& str(const std::string& n, int fixed = 1) { return add(Kind::kString, n, fixed); }
  Layout& nested(const std::string& n, const Layout& l, int fixed = 1);
  /// An int32 used as an array count, accepted in [0, max].
  Layout& count(const std::string& n, int32_t max);
  /// A variable-length array of kind k (or of the nested type l) whose count is the field count_name.
  Layout& array(Kind k, const std::string& n, const std::string& count_name);
  Layout& array(const std::string& n, const std::string& count_name, const Layout& l);

  std::string name;
  std::vector<Field> fields;
  /// For each field: the bytes and the number of fields of the run of fixed-size fields starting there (scalars and
  /// fixed arrays that are no array's count), {0, 0} where none starts; kept by the builder, so the check skips such
  /// a run in one step (a marker's 33 bytes after its label). Ignored unless it has one entry per field.
  std::vector<std::pair<uint32_t, uint32_t>> runs;

 private:
  Layout& add(Kind k, const std::string& n, int fixed);
  Layout& index();  ///< recomputes runs
};

/// The LCM fingerprint (getHash()) of a type by its name ("mocap_frame_t"), 0 if it has no layout.
uint64_t fingerprintOf(const std::string& type_name);
/// The layout of a type by its name ("mocap_frame_t"), nullptr if none.
const Layout* layoutByName(const std::string& type_name);
/// Every registered layout (for tests).
std::vector<const Layout*> allLayouts();

template <class T>
const Layout& layoutOf();  // specialised for each type of MOCART_WIRE_TYPES in wire.cpp
#define MOCART_WIRE_DECLARE(T) \
  template <>                  \
  const Layout& layoutOf<::mocart::T>();
MOCART_WIRE_TYPES(MOCART_WIRE_DECLARE)
#undef MOCART_WIRE_DECLARE

/// Checks bytes against a layout. fingerprint: the type's LCM hash (T::getHash()). Returns the reason on failure
/// ("string 'markers[3].label' length 0 at byte 57 (LCM counts the NUL: at least 1)"), nullopt if well formed.
std::optional<std::string> check(const Layout& l, uint64_t fingerprint, const void* data, size_t len);

template <class T>
std::optional<std::string> check(const void* data, size_t len) {
  return check(layoutOf<T>(), static_cast<uint64_t>(T::getHash()), data, len);
}

}  // namespace wire
}  // namespace mocart
