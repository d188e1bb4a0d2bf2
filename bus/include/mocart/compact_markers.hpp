// Compact marker channels (issue 27): a frame carries its layout's id and the positions only; the labels and ids go
// once in a marker_layout_t on the companion _LAYOUT channel, when they change and again once a second of frame time.
//
//   MOCAP_POINTS (mocap_points_t, cart frame)            + MOCAP_LAYOUT
//   MARKERS_WORLD_POINTS (markers_world_points_t, world)  + MARKERS_WORLD_LAYOUT
//   MARKERS_WORLD_SMOOTHED_POINTS                         + MARKERS_WORLD_SMOOTHED_LAYOUT
//
// Positions are int32 micrometres (world x and y from the message's cart position), residuals a byte of 50 um: a
// 50-marker frame is 710 bytes (MOCAP: 2,297), 100 markers 1,360, one datagram on a 1,500-byte link.
// LayoutSender is the publisher's half (when a layout message is due) and MarkerChannelWriter writes a channel with
// it; MarkerLayouts is the receiver's (the layouts seen, frames decoded with theirs), PointsStream holds the frames
// that came before any layout, and MarkerChannel reads a channel in either form. Pure: no bus, no clock.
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
#include <utility>
#include <vector>

namespace mocart::compact {

constexpr double kPositionUnitM = 1e-6;   ///< x_um, y_um, z_um
constexpr double kResidualUnitM = 50e-6;  ///< residual_50um
constexpr uint8_t kResidualMax = 254;     ///< 12.7 mm: larger residuals are written as this
constexpr uint8_t kResidualUnknown = 255;
constexpr int32_t kNotSeen = mocap_points_t::NOT_SEEN;
/// How often a layout is repeated while it does not change, us of frame time.
constexpr int64_t kLayoutRepeatUs = 1000000;

/// The marker channels: MOCAP, MARKERS_WORLD, MARKERS_WORLD_SMOOTHED, each also as _POINTS and _LAYOUT.
enum class MarkerForm { kNone, kLegacy, kPoints, kLayout };
struct MarkerChannelName {
  std::string base;  ///< the legacy channel: MOCAP, MARKERS_WORLD, MARKERS_WORLD_SMOOTHED ("" if not a marker channel)
  MarkerForm form = MarkerForm::kNone;
};
/// MOCAP_LAYOUT -> {MOCAP, kLayout}; MARKERS_WORLD -> {MARKERS_WORLD, kLegacy}; GYRO -> {"", kNone}.
MarkerChannelName markerChannel(std::string_view channel);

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
  /// the frame's layout_id either way: known_id if it is not 0 (the frame's own MocapFrame::layout_id, the hash of
  /// these labels and ids), else their hash.
  bool due(const std::vector<Marker>& markers, int64_t time_us, int64_t& id, int64_t known_id = 0);
  /// The layout message into buf (seq: its channel's, kept by the caller), noted as sent at time_us.
  void encode(const std::vector<Marker>& markers, int64_t id, int64_t time_us, int64_t seq, std::vector<uint8_t>& buf);
  int64_t sent() const { return sent_; }

 private:
  /// The id of these markers' labels and ids: the last one's if they are the last frame's (a frame's markers are
  /// its layout's, the same for thousands of frames; the hash walks every byte of every label).
  int64_t idOf(const std::vector<Marker>& markers, int64_t known_id);
  int64_t last_id_ = 0, last_us_ = 0, sent_ = 0;
  bool have_ = false;
  std::vector<std::string> labels_;  ///< of the markers idOf last hashed, with their ids
  std::vector<int32_t> ids_;
  int64_t hashed_id_ = 0;
  bool hashed_ = false;
};

/// mocap_points_t bytes of a frame with the given layout_id; positions beyond int32 micrometres are written as not
/// seen and counted in *out_of_range.
void encodeMocapPoints(const MocapFrame& f, int64_t device_utime, int64_t recv_utime, int64_t layout_id,
                       std::vector<uint8_t>& buf, int64_t* out_of_range = nullptr);
inline void encodeMocapPoints(const StampedMocap& f, int64_t layout_id, std::vector<uint8_t>& buf,
                              int64_t* out_of_range = nullptr) {
  encodeMocapPoints(f.sample, f.device_utime, f.recv_utime, layout_id, buf, out_of_range);
}
/// markers_world_points_t bytes of placed markers (x, y from w.cart's position).
void encodeWorldPoints(const WorldMarkers& w, int64_t seq, int64_t layout_id, std::vector<uint8_t>& buf,
                       int64_t* out_of_range = nullptr);

/// True if the bytes are one well-formed marker_layout_t whose layout_id is its content's (layoutId of its labels and
/// ids): a layout damaged in a way the wire check cannot see (a flipped byte in a label) fails. Into *out if given.
bool soundLayout(const void* data, size_t len, marker_layout_t* out = nullptr);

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

/// One marker channel in either form, read in arrival order: the legacy channel (every label in every frame: MOCAP,
/// MARKERS_WORLD, MARKERS_WORLD_SMOOTHED; logs made before issue 27) or its _POINTS successor with the _LAYOUT
/// channel. Every message of the three goes to feed(); the frames come out, in order, to fn. Frame is StampedMocap
/// (mocap) or WorldMarkers with its seq (world markers).
class MarkerChannel {
 public:
  using Form = MarkerForm;
  explicit MarkerChannel(std::string legacy)
      : legacy_(std::move(legacy)), points_(legacy_ + "_POINTS"), layout_(legacy_ + "_LAYOUT") {}
  Form formOf(std::string_view channel) const {
    return channel == points_   ? Form::kPoints
           : channel == layout_ ? Form::kLayout
           : channel == legacy_ ? Form::kLegacy
                                : Form::kNone;
  }
  const std::string& legacy() const { return legacy_; }
  const std::string& points() const { return points_; }
  const std::string& layout() const { return layout_; }
  PointsStream& stream() { return stream_; }
  const PointsStream& stream() const { return stream_; }

  /// A mocap message (any of the three channels): each frame it makes ready to fn(StampedMocap&), the reader's own
  /// (fn may change it: the next message overwrites it). False if the message (or a held frame it released) is
  /// malformed or does not fit its layout: counted in errors().
  template <class Fn>
  bool feedMocap(std::string_view channel, const void* data, size_t len, Fn&& fn) {
    bool ok = true;
    const auto one = [&](const void* d, size_t n) {
      const auto r = stream_.layouts().decodeMocap(d, n, mocap_.sample, &mocap_.device_utime, &mocap_.recv_utime);
      if (r == MarkerLayouts::Result::kOk) return fn(mocap_);
      ok = false, ++errors_;
    };
    switch (formOf(channel)) {
      case Form::kPoints: stream_.points(data, len, one); return ok;
      case Form::kLayout: return stream_.layout(data, len, one) ? ok : (++errors_, false);
      case Form::kLegacy:
        if (!decodeMocapInto(data, len, mocap_.sample)) return ++errors_, false;
        mocap_.device_utime = mocap_.recv_utime = 0;  // decodeMocapInto reads the frame only
        fn(mocap_);
        return true;
      case Form::kNone: break;
    }
    return true;
  }
  /// A world-markers message: each set it makes ready to fn(const WorldMarkers&, int64_t seq).
  template <class Fn>
  bool feedWorld(std::string_view channel, const void* data, size_t len, Fn&& fn) {
    bool ok = true;
    const auto one = [&](const void* d, size_t n) {
      int64_t seq = 0;
      if (stream_.layouts().decodeWorld(d, n, world_, &seq) == MarkerLayouts::Result::kOk) {
        return fn(static_cast<const WorldMarkers&>(world_), seq);
      }
      ok = false, ++errors_;
    };
    switch (formOf(channel)) {
      case Form::kPoints: stream_.points(data, len, one); return ok;
      case Form::kLayout: return stream_.layout(data, len, one) ? ok : (++errors_, false);
      case Form::kLegacy: {
        const auto m = decode<markers_world_t>(data, len);
        if (!m) return ++errors_, false;
        world_ = fromLcm(*m);
        fn(static_cast<const WorldMarkers&>(world_), m->seq);
        return true;
      }
      case Form::kNone: break;
    }
    return true;
  }
  /// Messages refused: malformed, a layout that is not its content, a frame that does not fit its layout.
  int64_t errors() const { return errors_; }

 private:
  std::string legacy_, points_, layout_;
  PointsStream stream_;
  StampedMocap mocap_;
  WorldMarkers world_;
  int64_t errors_ = 0;
};

/// Writes one marker channel in the compact form: the layout message first when due, then the points.
/// `out(channel, bytes, utime)` is called for each message.
class MarkerChannelWriter {
 public:
  explicit MarkerChannelWriter(const std::string& legacy) : points_(legacy + "_POINTS"), layout_(legacy + "_LAYOUT") {}
  /// A mocap frame (its seq its own) with its device and receive times; the layouts numbered by the writer.
  template <class Out>
  void writeMocap(const MocapFrame& f, int64_t device_utime, int64_t recv_utime, Out&& out) {
    int64_t id = 0;
    if (sender_.due(f.markers, f.time_us, id, f.layout_id)) {
      sender_.encode(f.markers, id, f.time_us, layout_seq_++, buf_);
      out(layout_, buf_, f.time_us);
    }
    encodeMocapPoints(f, device_utime, recv_utime, id, buf_, &out_of_range_);
    out(points_, buf_, f.time_us);
  }
  template <class Out>
  void writeMocap(const StampedMocap& f, Out&& out) {
    writeMocap(f.sample, f.device_utime, f.recv_utime, std::forward<Out>(out));
  }
  /// Placed markers with their channel's seq; layout_seq, the layout channel's next seq, kept by the caller.
  template <class Out>
  void writeWorld(const WorldMarkers& w, int64_t seq, int64_t& layout_seq, Out&& out) {
    int64_t id = 0;
    if (sender_.due(w.markers, w.time_us, id, w.layout_id)) {
      sender_.encode(w.markers, id, w.time_us, layout_seq++, buf_);
      out(layout_, buf_, w.time_us);
    }
    encodeWorldPoints(w, seq, id, buf_, &out_of_range_);
    out(points_, buf_, w.time_us);
  }
  /// The next layout is sent with the next frame whatever its time (a new session, a resume).
  void resendLayout() { sender_ = LayoutSender(); }
  const std::string& points() const { return points_; }
  const std::string& layout() const { return layout_; }
  int64_t layoutsSent() const { return sender_.sent(); }
  /// Positions beyond int32 micrometres (+-2,147 m from the cart) written as not seen.
  int64_t outOfRange() const { return out_of_range_; }

 private:
  std::string points_, layout_;
  LayoutSender sender_;
  std::vector<uint8_t> buf_;
  int64_t layout_seq_ = 0, out_of_range_ = 0;
};

}  // namespace mocart::compact
