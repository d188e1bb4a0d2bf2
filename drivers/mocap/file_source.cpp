// C3D and TRC files replayed as a live mocap stream at the file's rate times file_speed.
#include "marker_files.hpp"
#include "mocap_decoders.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/drivers/backend.hpp"
#include "mocart/process.hpp"

namespace mocart::drivers {

std::vector<SimEvent> markerFileEvents(const MarkerFile& f, const MocapTransform& tf, int64_t start) {
  std::vector<SimEvent> events;
  for (size_t i = 0; i < f.frames_m.size(); ++i) {
    mocap_frame_t msg;
    msg.utime = start + static_cast<int64_t>(std::llround(f.times_s[i] * 1e6));
    msg.seq = static_cast<int64_t>(i);
    msg.frame_number = static_cast<int64_t>(i + 1);
    msg.device_utime = static_cast<int64_t>(std::llround(f.times_s[i] * 1e6));
    msg.recv_utime = msg.utime;
    for (size_t k = 0; k < f.labels.size(); ++k) {
      marker_t mk;
      mk.label = f.labels[k];
      mk.id = static_cast<int32_t>(k);
      mk.visible = f.frames_m[i][k].allFinite();
      const Eigen::Vector3d p = mk.visible ? tf.apply(f.frames_m[i][k]) : Eigen::Vector3d::Constant(kNaN);
      mk.x_m = p.x(), mk.y_m = p.y(), mk.z_m = p.z();
      mk.residual_m = static_cast<float>(f.residuals_m[i][k]);
      msg.markers.push_back(mk);
    }
    msg.num_markers = static_cast<int32_t>(msg.markers.size());
    events.push_back({msg.utime, channels::kMocap, encode(msg)});
  }
  return events;
}

Backend makeFileBackend(const MocapDeviceConfig& m, const std::string& config_file) {
  if (m.file.empty()) throw ConfigError(config_file, "drivers.mocap.file", "a file is needed for source " + m.source);
  MarkerFile f;
  try {
    f = m.source == "c3d" ? readC3d(m.file, m.file_units) : readTrc(m.file, m.file_units);
  } catch (const MarkerFileError& e) {
    throw ConfigError(config_file, "drivers.mocap.file", e.what());
  }
  const int64_t start = (nowUtime() / 1000000 + 1) * 1000000;
  std::vector<SimEvent> events = markerFileEvents(f, MocapTransform(m), start);
  Backend b;
  const double speed = m.file_speed > 0 ? m.file_speed : 1e9;
  b.messages = std::make_unique<SimSource>(std::move(events), start, speed,
                                           m.file + ": " + std::to_string(f.frames_m.size()) + " frames of " +
                                               std::to_string(f.labels.size()) + " markers at " +
                                               std::to_string(f.rate_hz) + " Hz (" + f.units + ")");
  return b;
}

}  // namespace mocart::drivers
