#include "mocart/compact_markers.hpp"

#include "mocart/channels.hpp"

#include <cmath>
#include <cstring>
#include <limits>

namespace mocart::compact {

namespace {

constexpr size_t kMocapLayoutIdAt = 8 + 5 * 8;              // fingerprint, utime .. recv_utime
constexpr size_t kWorldLayoutIdAt = 8 + 3 * 8 + 1 + 3 * 8;  // fingerprint, utime, seq, frame, method, cart pose

uint64_t be64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return v;
}

/// Markers of the layout into the frame's markers (out_id: the frame's layout_id): nothing to do if the frame was
/// last decoded with the same layout (the reader's own frame, reused: 50 label compares a frame otherwise), else the
/// labels copied only where they differ.
void applyLayout(const std::vector<std::string>& labels, const std::vector<int32_t>& ids, int64_t id,
                 std::vector<Marker>& out, int64_t& out_id) {
  if (out_id == id && id != 0 && out.size() == labels.size()) return;
  out_id = id;
  out.resize(labels.size());
  for (size_t i = 0; i < labels.size(); ++i) {
    if (out[i].label != labels[i]) out[i].label = labels[i];
    out[i].id = ids[i];
  }
}

template <class Msg>
void fillPositions(Msg& m, const std::vector<Marker>& markers, double dx, double dy, int64_t* out_of_range) {
  const size_t n = markers.size();
  m.num_markers = static_cast<int32_t>(n);
  m.x_um.resize(n), m.y_um.resize(n), m.z_um.resize(n), m.residual_50um.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Marker& k = markers[i];
    int32_t x = kNotSeen, y = 0, z = 0;
    if (k.visible && k.p_m.allFinite()) {
      x = toMicrometres(k.p_m.x() - dx);
      y = toMicrometres(k.p_m.y() - dy);
      z = toMicrometres(k.p_m.z());
      if (x == kNotSeen || y == kNotSeen || z == kNotSeen) {
        if (out_of_range) ++*out_of_range;
        x = kNotSeen, y = 0, z = 0;
      }
    }
    m.x_um[i] = x, m.y_um[i] = y, m.z_um[i] = z;
    m.residual_50um[i] = x == kNotSeen ? kResidualUnknown : toResidualCode(k.residual_m);
  }
}

template <class Msg>
void readPositions(const Msg& m, double dx, double dy, std::vector<Marker>& out) {
  for (size_t i = 0; i < out.size(); ++i) {
    Marker& k = out[i];
    k.visible = m.x_um[i] != kNotSeen;
    if (k.visible) {
      k.p_m = {m.x_um[i] * kPositionUnitM + dx, m.y_um[i] * kPositionUnitM + dy, m.z_um[i] * kPositionUnitM};
      k.residual_m = residualFromCode(m.residual_50um[i]);
    } else {
      k.p_m = Eigen::Vector3d::Constant(kNaN);
      k.residual_m = kNaN;
    }
  }
}

}  // namespace

MarkerChannelName markerChannel(std::string_view channel) {
  for (const char* base : {channels::kMocap, channels::kMarkersWorld, channels::kMarkersWorldSmoothed}) {
    const std::string_view b = base;
    if (channel == b) return {std::string(b), MarkerForm::kLegacy};
    if (channel.size() <= b.size() || channel.substr(0, b.size()) != b) continue;
    const std::string_view rest = channel.substr(b.size());
    if (rest == "_POINTS") return {std::string(b), MarkerForm::kPoints};
    if (rest == "_LAYOUT") return {std::string(b), MarkerForm::kLayout};
  }
  return {};
}

namespace {
uint64_t fnv(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}
template <class Labels, class Ids>
int64_t layoutIdOf(size_t n, const Labels& label, const Ids& id) {
  uint64_t h = 14695981039346656037ULL;
  const auto count = static_cast<uint32_t>(n);
  h = fnv(h, &count, sizeof count);
  for (size_t i = 0; i < n; ++i) {
    const char* s = label(i).c_str();  // as LCM writes a string: up to its first NUL
    h = fnv(h, s, std::strlen(s) + 1);
  }
  for (size_t i = 0; i < n; ++i) {
    const int32_t v = id(i);
    h = fnv(h, &v, sizeof v);
  }
  return static_cast<int64_t>(h);
}
}  // namespace

int64_t layoutId(const std::vector<Marker>& markers) {
  return layoutIdOf(
      markers.size(), [&](size_t i) -> const std::string& { return markers[i].label; },
      [&](size_t i) { return markers[i].id; });
}

namespace {
/// std::round (half away from zero) of |v| < 2^62, exactly, without the library call (std::round is not inlined
/// without -ffast-math; it was a third of encoding a frame): the truncation and the remainder are both exact.
int64_t roundHalfAway(double v) {
  int64_t t = static_cast<int64_t>(v);
  const double frac = v - static_cast<double>(t);
  if (frac >= 0.5) ++t;
  if (frac <= -0.5) --t;
  return t;
}
}  // namespace

int32_t toMicrometres(double m) {
  const double v = m / kPositionUnitM;
  if (!(std::abs(v) < 4294967296.0)) return kNotSeen;  // beyond int32 whatever the rounding; NaN too
  const int64_t um = roundHalfAway(v);
  // kNotSeen itself is int32's minimum: the range that may be written stops one above it.
  if (um <= kNotSeen || um > std::numeric_limits<int32_t>::max()) return kNotSeen;
  return static_cast<int32_t>(um);
}

uint8_t toResidualCode(double residual_m) {
  if (!std::isfinite(residual_m) || residual_m < 0) return kResidualUnknown;
  const double code = residual_m / kResidualUnitM;
  return code >= kResidualMax ? kResidualMax : static_cast<uint8_t>(roundHalfAway(code));  // < 254.0: at most 254
}

double residualFromCode(uint8_t code) { return code == kResidualUnknown ? kNaN : code * kResidualUnitM; }

int64_t LayoutSender::idOf(const std::vector<Marker>& markers, int64_t known_id) {
  if (known_id != 0) return known_id;
  bool same = hashed_ && markers.size() == labels_.size();
  for (size_t i = 0; same && i < markers.size(); ++i) same = markers[i].id == ids_[i] && markers[i].label == labels_[i];
  if (same) return hashed_id_;
  labels_.resize(markers.size());
  ids_.resize(markers.size());
  for (size_t i = 0; i < markers.size(); ++i) labels_[i] = markers[i].label, ids_[i] = markers[i].id;
  hashed_id_ = layoutId(markers);
  hashed_ = true;
  return hashed_id_;
}

bool LayoutSender::due(const std::vector<Marker>& markers, int64_t time_us, int64_t& id, int64_t known_id) {
  id = idOf(markers, known_id);
  return !have_ || id != last_id_ || time_us < last_us_ || time_us - last_us_ >= kLayoutRepeatUs;
}

void LayoutSender::encode(const std::vector<Marker>& markers, int64_t id, int64_t time_us, int64_t seq,
                          std::vector<uint8_t>& buf) {
  marker_layout_t m;
  m.utime = time_us;
  m.seq = seq;
  ++sent_;
  m.layout_id = id;
  m.num_markers = static_cast<int32_t>(markers.size());
  m.labels.reserve(markers.size());
  m.ids.reserve(markers.size());
  for (const Marker& k : markers) m.labels.push_back(k.label), m.ids.push_back(k.id);
  encodeInto(m, buf);
  have_ = true;
  last_id_ = id;
  last_us_ = time_us;
}

void encodeMocapPoints(const MocapFrame& f, int64_t device_utime, int64_t recv_utime, int64_t layout_id,
                       std::vector<uint8_t>& buf, int64_t* out_of_range) {
  thread_local mocap_points_t m;
  m.utime = f.time_us;
  m.seq = f.seq;
  m.frame_number = f.frame_number;
  m.device_utime = device_utime;
  m.recv_utime = recv_utime;
  m.layout_id = layout_id;
  fillPositions(m, f.markers, 0.0, 0.0, out_of_range);
  encodeInto(m, buf);
}

void encodeWorldPoints(const WorldMarkers& w, int64_t seq, int64_t layout_id, std::vector<uint8_t>& buf,
                       int64_t* out_of_range) {
  thread_local markers_world_points_t m;
  m.utime = w.time_us;
  m.seq = seq;
  m.frame_number = w.frame_number;
  m.method = static_cast<int8_t>(w.method);
  m.cart_x_m = w.cart.x_m;
  m.cart_y_m = w.cart.y_m;
  m.cart_yaw_rad = w.cart.yaw_rad;
  m.layout_id = layout_id;
  // Offsets from the cart's position as the message carries it: a reader adds the same doubles back.
  fillPositions(m, w.markers, w.cart.x_m, w.cart.y_m, out_of_range);
  encodeInto(m, buf);
}

int64_t pointsLayoutId(const void* data, size_t len) {
  const auto* p = static_cast<const uint8_t*>(data);
  if (!p || len < 8) return 0;
  const uint64_t fp = be64(p);
  if (fp == static_cast<uint64_t>(mocap_points_t::getHash()) && len >= kMocapLayoutIdAt + 8)
    return static_cast<int64_t>(be64(p + kMocapLayoutIdAt));
  if (fp == static_cast<uint64_t>(markers_world_points_t::getHash()) && len >= kWorldLayoutIdAt + 8)
    return static_cast<int64_t>(be64(p + kWorldLayoutIdAt));
  return 0;
}

bool soundLayout(const void* data, size_t len, marker_layout_t* out) {
  marker_layout_t local;
  marker_layout_t& m = out ? *out : local;
  if (!decodeInto(data, len, m)) return false;
  const int64_t id = layoutIdOf(
      m.labels.size(), [&](size_t i) -> const std::string& { return m.labels[i]; }, [&](size_t i) { return m.ids[i]; });
  return id == m.layout_id;
}

bool MarkerLayouts::addLayout(const void* data, size_t len) {
  if (!soundLayout(data, len, &layout_msg_)) return ++bad_layouts_, false;
  const marker_layout_t& m = layout_msg_;
  const int64_t id = m.layout_id;
  ++added_;
  auto it = layouts_.find(id);
  if (it != layouts_.end()) {
    it->second.added = added_;  // a repeat: nothing to copy
    return true;
  }
  if (layouts_.size() >= kMaxLayouts) {  // the least recently seen goes
    auto oldest = layouts_.begin();
    for (auto j = layouts_.begin(); j != layouts_.end(); ++j) {
      if (j->second.added < oldest->second.added) oldest = j;
    }
    layouts_.erase(oldest);
    ++evicted_;
  }
  layouts_.emplace(id, Entry{m.labels, m.ids, added_});
  return true;
}

const MarkerLayouts::Entry* MarkerLayouts::find(int64_t id) const {
  const auto it = layouts_.find(id);
  return it == layouts_.end() ? nullptr : &it->second;
}

MarkerLayouts::Result MarkerLayouts::decodeMocap(const void* data, size_t len, MocapFrame& out, int64_t* device_utime,
                                                 int64_t* recv_utime) {
  if (!decodeInto(data, len, mocap_msg_)) return Result::kMalformed;
  const Entry* e = find(mocap_msg_.layout_id);
  if (!e) return Result::kNoLayout;
  if (e->labels.size() != static_cast<size_t>(mocap_msg_.num_markers)) return Result::kCountMismatch;
  out.time_us = mocap_msg_.utime;
  out.seq = mocap_msg_.seq;
  out.frame_number = mocap_msg_.frame_number;
  if (device_utime) *device_utime = mocap_msg_.device_utime;
  if (recv_utime) *recv_utime = mocap_msg_.recv_utime;
  applyLayout(e->labels, e->ids, mocap_msg_.layout_id, out.markers, out.layout_id);
  readPositions(mocap_msg_, 0.0, 0.0, out.markers);
  return Result::kOk;
}

MarkerLayouts::Result MarkerLayouts::decodeWorld(const void* data, size_t len, WorldMarkers& out, int64_t* seq) {
  if (!decodeInto(data, len, world_msg_)) return Result::kMalformed;
  const Entry* e = find(world_msg_.layout_id);
  if (!e) return Result::kNoLayout;
  if (e->labels.size() != static_cast<size_t>(world_msg_.num_markers)) return Result::kCountMismatch;
  out.time_us = world_msg_.utime;
  out.frame_number = world_msg_.frame_number;
  out.method = static_cast<Method>(world_msg_.method);
  out.cart = CartPose{};
  out.cart.time_us = world_msg_.utime;
  out.cart.method = out.method;
  out.cart.x_m = world_msg_.cart_x_m;
  out.cart.y_m = world_msg_.cart_y_m;
  out.cart.yaw_rad = world_msg_.cart_yaw_rad;
  if (seq) *seq = world_msg_.seq;
  applyLayout(e->labels, e->ids, world_msg_.layout_id, out.markers, out.layout_id);
  readPositions(world_msg_, world_msg_.cart_x_m, world_msg_.cart_y_m, out.markers);
  return Result::kOk;
}

}  // namespace mocart::compact
