// Mocap: QTM bytes -> mocart.mocap_frame_t on MOCAP, positions converted to metres and transformed from the
// mocap system's frame to the cart frame; QTM's timestamp mapped to host time (passive minimum latency).
#pragma once

#include "qtm_protocol.hpp"

#include "mocart/core/clock_sync.hpp"
#include "mocart/core/samples.hpp"
#include "mocart/device_config.hpp"
#include "mocart/drivers/device.hpp"

#include <Eigen/Core>

namespace mocart::drivers {

/// p_cart = R(roll, pitch, yaw) * p_mocap + t, in metres.
class MocapTransform {
 public:
  explicit MocapTransform(const MocapDeviceConfig& c);
  Eigen::Vector3d apply(const Eigen::Vector3d& p_mocap_m) const { return R_ * p_mocap_m + t_; }

 private:
  Eigen::Matrix3d R_;
  Eigen::Vector3d t_;
};

struct MarkerFile;
/// A marker file's frames as MOCAP messages (file_source.cpp): frame i at start + its file time, in the cart frame.
std::vector<Outgoing> markerFileEvents(const MarkerFile& f, const MocapTransform& tf, int64_t start);

class QtmDecoder : public ByteDecoder {
 public:
  explicit QtmDecoder(const MocapDeviceConfig& c);
  void decode(const uint8_t* data, size_t n, int64_t recv_utime, std::vector<Outgoing>& out) override;
  Counters counters() const override;
  int64_t errors() const override {
    return malformed_ + too_many_markers_ + error_packets_ + (reader_.error() ? 1 : 0);
  }
  int64_t seqGaps() const override { return frame_gaps_; }
  /// A new connection (QTM may have restarted its clock): drop any partial packet and start the clock map afresh.
  void streamRestarted() override {
    reader_.reset();
    map_.reset();
  }

 private:
  QtmPacketReader reader_;
  MocapTransform tf_;
  PassiveClockMap map_;
  std::vector<std::string> labels_;
  std::vector<QtmPacket> packets_;
  MocapOutgoing out_;
  int64_t seq_ = 0, last_frame_ = -1, frames_ = 0, frame_gaps_ = 0, malformed_ = 0, error_packets_ = 0,
          skipped_components_ = 0, label_mismatch_ = 0, too_many_markers_ = 0;
};

}  // namespace mocart::drivers
