// C3D and TRC files replayed as a live mocap stream at the file's rate times file_speed.
#include "mocap_decoders.hpp"
#include "mocart/io/marker_files.hpp"

#include "mocart/drivers/backend.hpp"
#include "mocart/process.hpp"

namespace mocart::drivers {

std::vector<SimEvent> markerFileEvents(const MarkerFile& f, const MocapTransform& tf, int64_t start) {
  std::vector<SimEvent> events;
  MocapOutgoing out;
  for (size_t i = 0; i < f.frames_m.size(); ++i) {
    StampedMocap s;
    s.device_utime = static_cast<int64_t>(std::llround(f.times_s[i] * 1e6));
    s.sample.time_us = start + s.device_utime;
    s.recv_utime = s.sample.time_us;
    s.sample.seq = static_cast<int64_t>(i);
    s.sample.frame_number = static_cast<int64_t>(i + 1);
    s.sample.markers.reserve(f.labels.size());
    for (size_t k = 0; k < f.labels.size(); ++k) {
      Marker mk;
      mk.label = f.labels[k];
      mk.id = static_cast<int32_t>(k);
      mk.visible = f.frames_m[i][k].allFinite();
      mk.p_m = mk.visible ? tf.apply(f.frames_m[i][k]) : Eigen::Vector3d::Constant(kNaN);
      mk.residual_m = f.residuals_m[i][k];
      s.sample.markers.push_back(std::move(mk));
    }
    out.add(s, events);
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
                                               std::to_string(f.rate_hz) + " Hz (" + f.units + labelNotes(f) + ")");
  return b;
}

}  // namespace mocart::drivers
