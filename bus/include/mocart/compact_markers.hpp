// Compact marker channels (issue 27): a frame carries its layout's id and the positions only; the labels and ids go
// once in a marker_layout_t on the companion _LAYOUT channel, when they change and again once a second of frame time.
//
//   MOCAP_POINTS (mocap_points_t, cart frame)            + MOCAP_LAYOUT
//   MARKERS_WORLD_POINTS (markers_world_points_t, world)  + MARKERS_WORLD_LAYOUT
//   MARKERS_WORLD_SMOOTHED_POINTS                         + MARKERS_WORLD_SMOOTHED_LAYOUT
//
// Positions are int32 micrometres (world x and y from the message's cart position), residuals a byte of 50 um: a
// 50-marker frame is 710 bytes (MOCAP: 2,297), 100 markers 1,360, one datagram on a 1,500-byte link.
// LayoutSender is the publisher's half (when a layout message is due), MarkerLayouts the receiver's (the layouts
// seen, frames decoded with theirs, frames whose layout has not come yet held until it does). Pure: no bus, no clock.
#pragma once

#include "mocart/convert.hpp"

#include <mocart/marker_layout_t.hpp>
#include <mocart/markers_world_points_t.hpp>
#include <mocart/mocap_points_t.hpp>

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace mocart::compact {

constexpr double kPositionUnitM = 1e-6;   ///< x_um, y_um, z_um
constexpr double kResidualUnitM = 50e-6;  ///< residual_50um
constexpr uint8_t kResidualMax = 254;     ///< 12.7 mm: larger residuals are written as this
constexpr uint8_t kResidualUnknown = 255;
constexpr int32_t kNotSeen = mocap_points_t::NOT_SEEN;
/// How often a layout is repeated while it does not change, us of frame time.
constexpr int64_t kLayoutRepeatUs = 1000000;

/// The layout channel of a points channel: MOCAP_POINTS -> MOCAP_LAYOUT (any *_POINTS -> *_LAYOUT; "" otherwise).
std::string layoutChannel(std::string_view points_channel);

/// FNV-1a 64 over the count, every label (with its NUL) and every id: the layout_id of these markers.
int64_t layoutId(const std::vector<Marker>& markers);

/// A position in micrometres, or kNotSeen for a marker not seen, not finite or beyond int32's +-2,147 m (counted by
/// the encoders as out_of_range). Round half away from zero.
int32_t toMicrometres(double m);
uint8_t toResidualCode(double residual_m);
double residualFromCode(uint8_t code);

/// The publisher's half, one per points channel: whether a frame needs its layout message first.
class LayoutSender {
 public:
  /// True if a layout message must go before a frame of these markers at time_us: the first frame, a different
  /// layout, or kLayoutRepeatUs of frame time since the last one sent (time going backwards counts as due). id gets
  /// the frame's layout_id either way.
  bool due(const std::vector<Marker>& markers, int64_t time_us, int64_t& id);
  /// The layout message (its seq numbered by this sender) into buf, and the sender notes it as sent at time_us.
  void encode(const std::vector<Marker>& markers, int64_t id, int64_t time_us, std::vector<uint8_t>& buf);
  int64_t sent() const { return seq_; }

 private:
  int64_t last_id_ = 0, last_us_ = 0, seq_ = 0;
  bool have_ = false;
};

/// mocap_points_t bytes of a frame with the given layout_id; positions beyond int32 micrometres are written as not
/// seen and counted in *out_of_range.
void encodeMocapPoints(const StampedMocap& f, int64_t layout_id, std::vector<uint8_t>& buf,
                       int64_t* out_of_range = nullptr);
/// markers_world_points_t bytes of placed markers (x, y from w.cart's position).
void encodeWorldPoints(const WorldMarkers& w, int64_t seq, int64_t layout_id, std::vector<uint8_t>& buf,
                       int64_t* out_of_range = nullptr);

/// The layout_id field of a points message of either type (0 if the bytes are too short or of another type).
int64_t pointsLayoutId(const void* data, size_t len);

/// The receiver's half: layouts by id (the newest kMaxLayouts), frames decoded with theirs.
class MarkerLayouts {
 public:
  static constexpr size_t kMaxLayouts = 64;
  enum class Result { kOk, kMalformed, kNoLayout, kCountMismatch };

  /// A marker_layout_t message; false (counted) if malformed or its layout_id is not its content's.
  bool addLayout(const void* data, size_t len);
  bool known(int64_t layout_id) const { return layouts_.count(layout_id) != 0; }

  /// A mocap_points_t message into a frame (labels and ids from its layout); the device and receive times into
  /// *stamps if given.
  Result decodeMocap(const void* data, size_t len, MocapFrame& out, int64_t* device_utime = nullptr,
                     int64_t* recv_utime = nullptr);
  /// A markers_world_points_t message into placed markers (cart: x, y, yaw, method and time of the message).
  Result decodeWorld(const void* data, size_t len, WorldMarkers& out, int64_t* seq = nullptr);

  int64_t layouts() const { return added_; }
  int64_t badLayouts() const { return bad_layouts_; }
  int64_t evicted() const { return evicted_; }

 private:
  struct Entry {
    std::vector<std::string> labels;
    std::vector<int32_t> ids;
    int64_t added = 0;
  };
  const Entry* find(int64_t id) const;
  std::map<int64_t, Entry> layouts_;
  marker_layout_t layout_msg_;
  mocap_points_t mocap_msg_;
  markers_world_points_t world_msg_;
  int64_t added_ = 0, bad_layouts_ = 0, evicted_ = 0;
};

/// One points channel with its _LAYOUT channel, read in arrival order (a live bus, or a log from its start or from
/// anywhere in it). Layouts precede their frames, so a frame whose layout is unknown once a layout has been seen is
/// counted (without_layout) and skipped; before the first layout (a late joiner, a log file that starts mid-session)
/// frames are held, up to kMaxHeld (the oldest dropped and counted beyond), and handed out in order when it comes.
class PointsStream {
 public:
  static constexpr size_t kMaxHeld = 1024;  ///< 5 s at 200 Hz: five repeats of a layout

  /// A message of the layout channel. Frames held for want of a first layout are then handed to fn(data, len) in
  /// order (those of another layout counted as without layout). False if the layout was malformed.
  template <class Fn>
  bool layout(const void* data, size_t len, Fn&& fn) {
    if (!layouts_.addLayout(data, len)) return false;
    while (!held_.empty()) {
      std::vector<uint8_t> b = std::move(held_.front());
      held_.pop_front();
      if (layouts_.known(pointsLayoutIdOf(b))) {
        fn(b.data(), b.size());
      } else {
        ++without_layout_;
      }
    }
    return true;
  }
  /// A message of the points channel: to fn(data, len) at once if its layout is known; held before any layout;
  /// counted otherwise.
  template <class Fn>
  void points(const void* data, size_t len, Fn&& fn) {
    const int64_t id = pointsLayoutId(data, len);
    if (layouts_.known(id)) return fn(data, len);
    if (layouts_.layouts() > 0) {
      ++without_layout_;
      return;
    }
    if (held_.size() >= kMaxHeld) held_.pop_front(), ++held_dropped_;
    const auto* p = static_cast<const uint8_t*>(data);
    held_.emplace_back(p, p + len);
  }
  MarkerLayouts& layouts() { return layouts_; }
  const MarkerLayouts& layouts() const { return layouts_; }
  /// Frames skipped for want of their layout, dropped from a full hold, and still held (no layout came yet: at the
  /// end of a log, lost).
  int64_t withoutLayout() const { return without_layout_; }
  int64_t heldDropped() const { return held_dropped_; }
  size_t held() const { return held_.size(); }

 private:
  static int64_t pointsLayoutIdOf(const std::vector<uint8_t>& b) { return pointsLayoutId(b.data(), b.size()); }
  MarkerLayouts layouts_;
  std::deque<std::vector<uint8_t>> held_;
  int64_t without_layout_ = 0, held_dropped_ = 0;
};


}  // namespace mocart::compact
