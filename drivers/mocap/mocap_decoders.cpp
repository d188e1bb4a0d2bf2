#include "mocap_decoders.hpp"

#include "mocart/core/geometry.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>

namespace mocart::drivers {

MocapTransform::MocapTransform(const MocapDeviceConfig& c) {
  const double r = deg2rad(c.rotation_rpy_deg[0]), p = deg2rad(c.rotation_rpy_deg[1]),
               y = deg2rad(c.rotation_rpy_deg[2]);
  R_ = (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
        Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
           .toRotationMatrix();
  t_ = {c.translation_m[0], c.translation_m[1], c.translation_m[2]};
}

QtmDecoder::QtmDecoder(const MocapDeviceConfig& c) : tf_(c), map_(c.max_clock_drift) {}

void QtmDecoder::decode(const uint8_t* data, size_t n, int64_t recv, std::vector<Outgoing>& out) {
  packets_.clear();
  reader_.feed(data, n, packets_);
  for (const QtmPacket& p : packets_) {
    if (p.type == static_cast<uint32_t>(QtmPacketType::kXml)) {
      const auto labels = parseQtm3dLabels(p.text());
      if (!labels.empty()) labels_ = labels;
      continue;
    }
    if (p.type == static_cast<uint32_t>(QtmPacketType::kError)) {
      ++error_packets_;
      continue;
    }
    if (p.type != static_cast<uint32_t>(QtmPacketType::kData)) continue;
    QtmFrame f;
    if (!parseQtmData(p.payload, f)) {
      ++malformed_;
      continue;
    }
    skipped_components_ += f.skipped_components;
    if (!f.has_markers) continue;
    if (f.markers.size() > static_cast<size_t>(wire::kMaxMarkers)) {
      ++too_many_markers_;  // mocap_frame_t's limit: such a frame could not be decoded by any subscriber
      continue;
    }
    if (last_frame_ >= 0 && f.frame_number > last_frame_ + 1) frame_gaps_ += f.frame_number - last_frame_ - 1;
    last_frame_ = f.frame_number;
    ++frames_;
    const bool labelled = f.component != QtmComponent::k3dNoLabels;
    if (labelled && !labels_.empty() && labels_.size() != f.markers.size()) ++label_mismatch_;
    // QTM's u64 timestamp; one beyond int64 is wild by definition (saturated, then rejected by the map).
    const auto dev =
        f.timestamp_us > static_cast<uint64_t>(INT64_MAX) ? INT64_MAX : static_cast<int64_t>(f.timestamp_us);
    StampedMocap s;
    s.sample.time_us = map_.update(dev, recv);  // a wild timestamp: stamped with the receive time, counted
    s.sample.seq = seq_++;
    s.sample.frame_number = f.frame_number;
    s.device_utime = dev;
    s.recv_utime = recv;
    s.sample.markers.reserve(f.markers.size());
    for (size_t i = 0; i < f.markers.size(); ++i) {
      const QtmMarker& q = f.markers[i];
      Marker k;
      k.label = labelled && i < labels_.size() ? labels_[i] : "";
      k.id = static_cast<int32_t>(q.id);
      const Eigen::Vector3d mm(q.x_mm, q.y_mm, q.z_mm);
      k.visible = mm.allFinite();
      k.p_m = k.visible ? tf_.apply(mm * 1e-3) : Eigen::Vector3d::Constant(kNaN);
      // (float arithmetic, as the message carries a float)
      k.residual_m = q.residual_mm >= 0 && k.visible ? q.residual_mm * 1e-3f : kNaN;
      s.sample.markers.push_back(std::move(k));
    }
    out_.add(s, out);
  }
}

Counters QtmDecoder::counters() const {
  return {{"frames", frames_},
          {"frame_gaps", frame_gaps_},
          {"malformed_packets", malformed_},
          {"error_packets", error_packets_},
          {"skipped_components", skipped_components_},
          {"label_count_mismatch", label_mismatch_},
          {"labels", static_cast<int64_t>(labels_.size())},
          {"too_many_markers", too_many_markers_},
          {"out_of_range_markers", out_.outOfRange()},
          {"clock_rejected", map_.rejected()},
          {"clock_resyncs", map_.resyncs()}};
}

}  // namespace mocart::drivers
