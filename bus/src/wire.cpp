#include "mocart/wire.hpp"

#include "mocart/core/bytes.hpp"

#include <mocart/cart_pose_t.hpp>
#include <mocart/cart_session_t.hpp>
#include <mocart/clock_ping_t.hpp>
#include <mocart/clock_pong_t.hpp>
#include <mocart/encoders_t.hpp>
#include <mocart/estimator_ack_t.hpp>
#include <mocart/ground_truth_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/log_chunk_t.hpp>
#include <mocart/log_metadata_t.hpp>
#include <mocart/log_source_t.hpp>
#include <mocart/marker_layout_t.hpp>
#include <mocart/marker_t.hpp>
#include <mocart/markers_world_points_t.hpp>
#include <mocart/markers_world_t.hpp>
#include <mocart/mocap_frame_t.hpp>
#include <mocart/mocap_points_t.hpp>
#include <mocart/raw_bytes_t.hpp>
#include <mocart/recorder_status_t.hpp>
#include <mocart/session_info_t.hpp>
#include <mocart/status_t.hpp>
#include <mocart/vibration_t.hpp>

#include <array>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace mocart::wire {

// ---- the layouts, in the order of each .lcm file ------------------------------------------------------------------

namespace {

const Layout& markerL() {
  static const Layout l =
      Layout("marker_t").str("label").i32("id").f64("x_m").f64("y_m").f64("z_m").boolean("visible").f32("residual_m");
  return l;
}

}  // namespace

template <>
const Layout& layoutOf<::mocart::marker_t>() {
  return markerL();
}

template <>
const Layout& layoutOf<::mocart::encoders_t>() {
  static const Layout l = Layout("encoders_t")
                              .i64("utime")
                              .i64("seq")
                              .i64("device_utime")
                              .i64("recv_utime")
                              .i64("left_count")
                              .i64("right_count")
                              .i32("flags");
  return l;
}

template <>
const Layout& layoutOf<::mocart::gyro_t>() {
  static const Layout l = Layout("gyro_t")
                              .i64("utime")
                              .i64("seq")
                              .i64("device_utime")
                              .i64("recv_utime")
                              .f64("yaw_rate_radps")
                              .f64("delta_angle_rad")
                              .f64("dt_s")
                              .boolean("valid")
                              .f32("temperature_c");
  return l;
}

template <>
const Layout& layoutOf<::mocart::mocap_frame_t>() {
  static const Layout l = Layout("mocap_frame_t")
                              .i64("utime")
                              .i64("seq")
                              .i64("frame_number")
                              .i64("device_utime")
                              .i64("recv_utime")
                              .count("num_markers", kMaxMarkers)
                              .array("markers", "num_markers", markerL());
  return l;
}

template <>
const Layout& layoutOf<::mocart::cart_pose_t>() {
  static const Layout l = Layout("cart_pose_t")
                              .i64("utime")
                              .i64("seq")
                              .i8("method")
                              .f64("x_m")
                              .f64("y_m")
                              .f64("yaw_rad")
                              .f64("forward_speed_mps")
                              .f64("yaw_rate_radps")
                              .f64("covariance", 9)
                              .f64("distance_m")
                              .i32("stale_inputs")
                              .boolean("valid");
  return l;
}

template <>
const Layout& layoutOf<::mocart::markers_world_t>() {
  static const Layout l = Layout("markers_world_t")
                              .i64("utime")
                              .i64("seq")
                              .i64("frame_number")
                              .i8("method")
                              .f64("cart_x_m")
                              .f64("cart_y_m")
                              .f64("cart_yaw_rad")
                              .count("num_markers", kMaxMarkers)
                              .array("markers", "num_markers", markerL());
  return l;
}

template <>
const Layout& layoutOf<::mocart::marker_layout_t>() {
  static const Layout l = Layout("marker_layout_t")
                              .i64("utime")
                              .i64("seq")
                              .i64("layout_id")
                              .count("num_markers", kMaxMarkers)
                              .array(Kind::kString, "labels", "num_markers")
                              .array(Kind::kI32, "ids", "num_markers");
  return l;
}

template <>
const Layout& layoutOf<::mocart::mocap_points_t>() {
  static const Layout l = Layout("mocap_points_t")
                              .i64("utime")
                              .i64("seq")
                              .i64("frame_number")
                              .i64("device_utime")
                              .i64("recv_utime")
                              .i64("layout_id")
                              .count("num_markers", kMaxMarkers)
                              .array(Kind::kI32, "x_um", "num_markers")
                              .array(Kind::kI32, "y_um", "num_markers")
                              .array(Kind::kI32, "z_um", "num_markers")
                              .array(Kind::kByte, "residual_50um", "num_markers");
  return l;
}

template <>
const Layout& layoutOf<::mocart::markers_world_points_t>() {
  static const Layout l = Layout("markers_world_points_t")
                              .i64("utime")
                              .i64("seq")
                              .i64("frame_number")
                              .i8("method")
                              .f64("cart_x_m")
                              .f64("cart_y_m")
                              .f64("cart_yaw_rad")
                              .i64("layout_id")
                              .count("num_markers", kMaxMarkers)
                              .array(Kind::kI32, "x_um", "num_markers")
                              .array(Kind::kI32, "y_um", "num_markers")
                              .array(Kind::kI32, "z_um", "num_markers")
                              .array(Kind::kByte, "residual_50um", "num_markers");
  return l;
}

template <>
const Layout& layoutOf<::mocart::vibration_t>() {
  static const Layout l = Layout("vibration_t")
                              .i64("utime")
                              .i64("seq")
                              .i64("frame_number")
                              .i8("method")
                              .i16("references")
                              .boolean("valid")
                              .boolean("applied")
                              .f64("offset_m", 3);
  return l;
}

template <>
const Layout& layoutOf<::mocart::ground_truth_t>() {
  static const Layout l = Layout("ground_truth_t")
                              .i64("utime")
                              .i64("seq")
                              .f64("x_m")
                              .f64("y_m")
                              .f64("yaw_rad")
                              .f64("forward_speed_mps")
                              .f64("yaw_rate_radps")
                              .f64("distance_m")
                              .i8("stance")
                              .count("num_markers", kMaxMarkers)
                              .array("markers", "num_markers", markerL());
  return l;
}

template <>
const Layout& layoutOf<::mocart::session_info_t>() {
  static const Layout l = Layout("session_info_t")
                              .i64("utime")
                              .str("scenario")
                              .i64("seed")
                              .str("path_kind")
                              .i8("direction")
                              .f64("path_length_m")
                              .boolean("closed")
                              .f64("speed_factor")
                              .i64("start_utime");
  return l;
}

template <>
const Layout& layoutOf<::mocart::cart_session_t>() {
  static const Layout l =
      Layout("cart_session_t").i64("utime").str("cart").str("session_id").i64("start_utime").str("state");
  return l;
}

template <>
const Layout& layoutOf<::mocart::status_t>() {
  static const Layout l = Layout("status_t")
                              .i64("utime")
                              .str("process")
                              .str("host")
                              .i32("pid")
                              .str("state")
                              .i64("messages_in")
                              .i64("messages_out")
                              .i64("errors")
                              .i64("drops")
                              .i64("seq_gaps")
                              .count("num_counters", kMaxCounters)
                              .array(Kind::kString, "counter_names", "num_counters")
                              .array(Kind::kI64, "counter_values", "num_counters");
  return l;
}

template <>
const Layout& layoutOf<::mocart::estimator_ack_t>() {
  static const Layout l = Layout("estimator_ack_t").i64("utime").str("channel").i64("seq").i64("handled");
  return l;
}

template <>
const Layout& layoutOf<::mocart::clock_ping_t>() {
  static const Layout l = Layout("clock_ping_t").i64("utime").i64("nonce").str("process").str("host").i32("pid");
  return l;
}

template <>
const Layout& layoutOf<::mocart::clock_pong_t>() {
  static const Layout l = Layout("clock_pong_t")
                              .i64("utime")
                              .i64("ping_utime")
                              .i64("recv_utime")
                              .i64("nonce")
                              .str("process")
                              .str("host")
                              .i32("pid")
                              .str("reference_host")
                              .i32("reference_pid");
  return l;
}

template <>
const Layout& layoutOf<::mocart::raw_bytes_t>() {
  static const Layout l = Layout("raw_bytes_t")
                              .i64("utime")
                              .i64("seq")
                              .str("source")
                              .count("num_bytes", kMaxRawBytes)
                              .array(Kind::kByte, "data", "num_bytes");
  return l;
}

template <>
const Layout& layoutOf<::mocart::log_metadata_t>() {
  static const Layout l = Layout("log_metadata_t")
                              .i64("utime")
                              .i64("session_id")
                              .i32("file_index")
                              .i64("session_start_utime")
                              .i64("messages_before")
                              .str("recorder")
                              .str("mocart_revision")
                              .str("lcm_version")
                              .str("host")
                              .str("user")
                              .i32("pid")
                              .str("lcm_url")
                              .str("channels")
                              .str("command_line")
                              .str("options_json");
  return l;
}

template <>
const Layout& layoutOf<::mocart::log_source_t>() {
  static const Layout l =
      Layout("log_source_t").i64("utime").str("path").i64("bytes").boolean("replaced").str("writer");
  return l;
}

template <>
const Layout& layoutOf<::mocart::log_chunk_t>() {
  static const Layout l = Layout("log_chunk_t")
                              .i64("utime")
                              .i64("first_event")
                              .i32("num_events")
                              .i8("codec")
                              .i32("body_bytes")
                              .count("num_bytes", kMaxChunkBytes)
                              .i32("data_crc32")
                              .array(Kind::kByte, "data", "num_bytes");
  return l;
}

template <>
const Layout& layoutOf<::mocart::recorder_status_t>() {
  static const Layout l = Layout("recorder_status_t")
                              .i64("utime")
                              .i64("seq")
                              .i64("session_id")
                              .i32("file_index")
                              .str("state")
                              .i64("received")
                              .i64("written")
                              .i64("queued_messages")
                              .i64("queued_bytes")
                              .i64("max_queued_bytes")
                              .i64("queue_cap_bytes")
                              .i64("cap_drops")
                              .i64("unwritten")
                              .i64("write_errors")
                              .str("last_error")
                              .i64("kernel_drops")
                              .i64("recv_buf_bytes")
                              .i64("bytes_written")
                              .i64("fsyncs")
                              .i64("max_write_latency_us")
                              .i64("own_echoes")
                              .count("num_channels", kMaxCounters)
                              .array(Kind::kString, "channel", "num_channels")
                              .array(Kind::kI64, "channel_received", "num_channels")
                              .array(Kind::kI64, "channel_cap_drops", "num_channels")
                              .array(Kind::kI64, "channel_seq_gaps", "num_channels")
                              .array(Kind::kI64, "channel_last_seq", "num_channels");
  return l;
}

std::vector<const Layout*> allLayouts() {
  std::vector<const Layout*> v;
#define MOCART_WIRE_LIST(T) v.push_back(&layoutOf<::mocart::T>());
  MOCART_WIRE_TYPES(MOCART_WIRE_LIST)
#undef MOCART_WIRE_LIST
  return v;
}

uint64_t fingerprintOf(const std::string& type_name) {
#define MOCART_WIRE_HASH(T) \
  if (type_name == #T) return static_cast<uint64_t>(::mocart::T::getHash());
  MOCART_WIRE_TYPES(MOCART_WIRE_HASH)
#undef MOCART_WIRE_HASH
  return 0;
}

const Layout* layoutByName(const std::string& type_name) {
  for (const Layout* l : allLayouts()) {
    if (l->name == type_name) return l;
  }
  return nullptr;
}

// ---- the builder --------------------------------------------------------------------------------------------------

Layout& Layout::add(Kind k, const std::string& n, int fixed) {
  if (fixed < 1) throw std::logic_error("wire layout " + name + "." + n + ": fixed count must be >= 1");
  Field f{k, n};
  f.fixed_count = fixed;
  fields.push_back(f);
  return index();
}

Layout& Layout::nested(const std::string& n, const Layout& l, int fixed) {
  add(Kind::kStruct, n, fixed);
  fields.back().nested = &l;
  return index();
}

Layout& Layout::count(const std::string& n, int32_t max) {
  add(Kind::kI32, n, 1);
  fields.back().max_count = max;
  return index();
}

Layout& Layout::array(Kind k, const std::string& n, const std::string& count_name) {
  int idx = -1;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (fields[i].name == count_name) idx = static_cast<int>(i);
  }
  if (idx < 0 || fields[static_cast<size_t>(idx)].kind != Kind::kI32 ||
      fields[static_cast<size_t>(idx)].max_count <= 0) {
    throw std::logic_error("wire layout " + name + "." + n + ": '" + count_name +
                           "' must be an earlier field declared with count()");
  }
  add(k, n, 1);
  fields.back().count_field = idx;
  return index();
}

Layout& Layout::array(const std::string& n, const std::string& count_name, const Layout& l) {
  array(Kind::kStruct, n, count_name);
  fields.back().nested = &l;
  return index();
}

// ---- the check ----------------------------------------------------------------------------------------------------

namespace {

size_t fixedSize(Kind k) {
  switch (k) {
    case Kind::kI8:
    case Kind::kBool:
    case Kind::kByte: return 1;
    case Kind::kI16: return 2;
    case Kind::kI32:
    case Kind::kF32: return 4;
    case Kind::kI64:
    case Kind::kF64: return 8;
    default: return 0;
  }
}

int32_t signed32(const uint8_t* p) { return static_cast<int32_t>(be32(p)); }

bool plainField(const Field& f) {
  return f.kind != Kind::kString && f.kind != Kind::kStruct && f.count_field < 0 && f.max_count == 0;
}

}  // namespace

Layout& Layout::index() {
  runs.assign(fields.size(), {0, 0});
  for (size_t i = fields.size(); i-- > 0;) {
    if (!plainField(fields[i])) continue;
    const auto bytes = static_cast<uint32_t>(fixedSize(fields[i].kind) * static_cast<size_t>(fields[i].fixed_count));
    const auto after = i + 1 < fields.size() ? runs[i + 1] : std::pair<uint32_t, uint32_t>{0, 0};
    runs[i] = {bytes + after.first, 1 + after.second};
  }
  return *this;
}

namespace {

class Walker {
 public:
  /// Walks bytes p[start, n).
  Walker(const uint8_t* p, size_t n, size_t start) : p_(p), n_(n), pos_(start) {}
  size_t pos() const { return pos_; }
  size_t left() const { return n_ - pos_; }

  /// Walks one instance of l. Names for the reason are built only on failure (from path_).
  std::optional<std::string> walk(const Layout& l, int depth) {
    if (depth > 8) return "nesting deeper than 8 levels in the layout of " + l.name;
    // int32 fields seen, for counts (size of the layout, not input): one row per nesting level, in the walker, for
    // every layout mocart has (a heap vector here was an allocation per marker of every mocap frame). A count is
    // always read (below) before the array that uses it.
    std::vector<int32_t> large;
    if (l.fields.size() > kStackFields) large.assign(l.fields.size(), 0);
    int32_t* values = large.empty() ? values_[static_cast<size_t>(depth)].data() : large.data();
    const bool runs = l.runs.size() == l.fields.size();
    for (size_t i = 0; i < l.fields.size(); ++i) {
      // A run of fixed-size fields that fits: skipped at once. One that does not is walked field by field below,
      // for the reason naming the field.
      if (runs && l.runs[i].second > 0 && left() >= l.runs[i].first) {
        pos_ += l.runs[i].first;
        i += l.runs[i].second - 1;
        continue;
      }
      const Field& f = l.fields[i];
      const int32_t n = f.count_field >= 0 ? values[static_cast<size_t>(f.count_field)] : f.fixed_count;
      const bool is_array = f.count_field >= 0 || f.fixed_count != 1;
      if (f.kind == Kind::kString || f.kind == Kind::kStruct) {
        push(&f.name);
        for (int32_t k = 0; k < n; ++k) {
          if (is_array) path_[depth_ - 1].second = k;
          auto r = f.kind == Kind::kString ? string() : walk(*f.nested, depth + 1);
          if (r) return r;
        }
        --depth_;
        continue;
      }
      const size_t need = fixedSize(f.kind) * static_cast<size_t>(n);  // n <= max_count or a small fixed count
      if (left() < need) {
        push(&f.name);
        return "truncated: field '" + name() + "' needs " + std::to_string(need) + " bytes at byte " +
               std::to_string(pos_) + ", " + std::to_string(left()) + " left";
      }
      if (f.kind == Kind::kI32 && n == 1) values[i] = signed32(p_ + pos_);
      if (f.max_count > 0 && (values[i] < 0 || values[i] > f.max_count)) {
        push(&f.name);
        return "count '" + name() + "' = " + std::to_string(values[i]) + " at byte " + std::to_string(pos_) +
               " outside [0, " + std::to_string(f.max_count) + "]";
      }
      pos_ += need;
    }
    return std::nullopt;
  }

 private:
  static constexpr size_t kStackFields = 64;
  /// The field path for the reason: at most one entry per nesting level (walk stops below depth 8), so a fixed array
  /// (a vector here was an allocation per message).
  void push(const std::string* n) { path_[depth_++] = {n, -1}; }

  std::string name() const {
    std::string s;
    for (size_t d = 0; d < depth_; ++d) {
      const auto& [n, k] = path_[d];
      if (!s.empty()) s += '.';
      s += *n;
      if (k >= 0) s += "[" + std::to_string(k) + "]";
    }
    return s;
  }

  std::optional<std::string> string() {
    if (left() < 4) {
      return "truncated: string '" + name() + "' length needs 4 bytes at byte " + std::to_string(pos_) + ", " +
             std::to_string(left()) + " left";
    }
    const int32_t len = signed32(p_ + pos_);
    if (len < 1) {
      return "string '" + name() + "' length " + std::to_string(len) + " at byte " + std::to_string(pos_) +
             " (LCM counts the NUL: at least 1)";
    }
    if (len - 1 > kMaxString) {
      return "string '" + name() + "' length " + std::to_string(len) + " at byte " + std::to_string(pos_) + " above " +
             std::to_string(kMaxString);
    }
    if (static_cast<size_t>(len) > left() - 4) {
      return "truncated: string '" + name() + "' of " + std::to_string(len) + " bytes at byte " + std::to_string(pos_) +
             ", " + std::to_string(left() - 4) + " left after its length";
    }
    pos_ += 4;
    if (p_[pos_ + static_cast<size_t>(len) - 1] != 0) {
      return "string '" + name() + "' at byte " + std::to_string(pos_ - 4) + " is not NUL-terminated";
    }
    // LCM writes strings up to their first NUL (strlen): an earlier NUL never comes from an LCM encoder.
    if (len > 1 && std::memchr(p_ + pos_, 0, static_cast<size_t>(len) - 1)) {
      return "string '" + name() + "' at byte " + std::to_string(pos_ - 4) + " has a NUL before its end";
    }
    pos_ += static_cast<size_t>(len);
    return std::nullopt;
  }

  const uint8_t* p_;
  size_t n_;
  size_t pos_;
  std::array<std::pair<const std::string*, int32_t>, 16> path_{};
  size_t depth_ = 0;
  std::array<std::array<int32_t, kStackFields>, 9> values_;  ///< walk's count values per depth (0-8): not cleared
};

}  // namespace

std::optional<std::string> check(const Layout& l, uint64_t fingerprint, const void* data, size_t len) {
  const auto* p = static_cast<const uint8_t*>(data);
  if (len < 8 || !p) return l.name + ": " + std::to_string(len) + " bytes, shorter than the 8-byte fingerprint";
  uint64_t h = 0;
  for (int i = 0; i < 8; ++i) h = (h << 8) | p[i];
  if (h != fingerprint) return l.name + ": wrong fingerprint (another type, or not an LCM message)";
  Walker w(p, len, 8);
  if (auto r = w.walk(l, 0)) return l.name + ": " + *r;
  if (w.left() != 0) {
    return l.name + ": " + std::to_string(w.left()) + " bytes after the last field (message of " + std::to_string(len) +
           " bytes, layout ends at byte " + std::to_string(w.pos()) + ")";
  }
  return std::nullopt;
}

}  // namespace mocart::wire
