// Marker files from disk: TRC text read whole and parsed (marker_files.cpp), C3D rewritten as Intel (c3d_processor.hpp:
// ezc3d 1.7.2 refuses MIPS), its points read from that image, its parameters through ezc3d (which reads only from a
// path).
#include "mocart/io/c3d_processor.hpp"
#include "mocart/io/marker_files.hpp"

#include "mocart/wire.hpp"

#include <ezc3d/ezc3d_all.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>

namespace mocart::drivers {

namespace c3d = mocart::io::c3d;

namespace {

std::string trimmed(std::string s) {
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

/// EVENT:LABELS, CONTEXTS and TIMES (2 x n: minutes, seconds from the capture's start), if the file has them, then
/// EVENT2, EVENT3, ... (a parameter dimension holds at most 255 events: mocart-export continues there).
void readC3dEvents(const ezc3d::c3d& c, MarkerFile& f, const std::string& group = "EVENT", int next = 2) {
  if (!c.parameters().isGroup(group)) return;
  const auto& ev = c.parameters().group(group);
  if (!ev.isParameter("LABELS") || !ev.isParameter("TIMES")) return;
  const std::vector<std::string> labels = ev.parameter("LABELS").valuesAsString();
  const std::vector<double> times = ev.parameter("TIMES").valuesAsDouble();
  std::vector<std::string> contexts;
  if (ev.isParameter("CONTEXTS")) contexts = ev.parameter("CONTEXTS").valuesAsString();
  const double start_s = static_cast<double>(c.header().firstFrame()) / f.rate_hz;
  for (size_t i = 0; i < labels.size() && 2 * i + 1 < times.size(); ++i) {
    MarkerEvent e;
    e.label = trimmed(labels[i]);
    e.context = i < contexts.size() ? trimmed(contexts[i]) : "";
    e.time_s = 60.0 * times[2 * i] + times[2 * i + 1] - start_s;
    f.events.push_back(e);
  }
  readC3dEvents(c, f, "EVENT" + std::to_string(next), next + 1);
}

std::vector<uint8_t> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MarkerFileError(path + ": cannot open");
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// A converted image on disk for ezc3d (which reads only from a path), removed when it goes out of scope.
class TempC3d {
 public:
  explicit TempC3d(const std::vector<uint8_t>& image) {
    std::string pattern = (std::filesystem::temp_directory_path() / "mocart-c3d-XXXXXX.c3d").string();
    const int fd = mkstemps(pattern.data(), 4);
    if (fd < 0) throw MarkerFileError("cannot create a temporary file " + pattern + " for the converted C3D");
    path_ = pattern;
    size_t done = 0;
    while (done < image.size()) {
      const ssize_t n = ::write(fd, image.data() + done, image.size() - done);
      if (n <= 0) {
        ::close(fd);
        throw MarkerFileError(path_ + ": cannot write the converted C3D");
      }
      done += static_cast<size_t>(n);
    }
    ::close(fd);
  }
  ~TempC3d() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  TempC3d(const TempC3d&) = delete;
  TempC3d& operator=(const TempC3d&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};
}  // namespace

MarkerFile readTrc(const std::string& path, const std::string& units_override) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MarkerFileError(path + ": cannot open");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parseTrc(text, path, units_override, static_cast<size_t>(wire::kMaxMarkers));
}

namespace {
/// The points of the Intel image's frames (framesToRead: the frames the file declares, as the data holds them),
/// in metres (scale: the file's unit in m); a point is seen when its 4th word is not negative and its coordinates
/// are numbers, its residual that word's low byte x |POINT:SCALE|.
void readC3dPoints(const std::vector<uint8_t>& intel, const c3d::ConversionReport& layout, double scale,
                   MarkerFile& f) {
  const double residual_step = std::fabs(layout.point_scale);
  const size_t n = c3d::framesToRead(layout);
  for (size_t i = 0; i < n; ++i) {
    std::vector<Eigen::Vector3d> p(f.labels.size(), Eigen::Vector3d::Constant(kNotSeen));
    std::vector<double> r(f.labels.size(), kNotSeen);
    for (size_t m = 0; m < f.labels.size(); ++m) {
      const c3d::PointSample s = c3d::pointAt(intel, layout, i, m);
      const Eigen::Vector3d q(s.x, s.y, s.z);
      if (s.meta >= 0 && q.allFinite()) {
        p[m] = q * scale;
        r[m] = (s.meta & 0xFF) * residual_step * scale;
      }
    }
    f.times_s.push_back(static_cast<double>(i) / f.rate_hz);
    f.frames_m.push_back(std::move(p));
    f.residuals_m.push_back(std::move(r));
  }
}

/// The labels of the file's points (POINT:USED of them: labels beyond are not markers; a point without a label
/// is named *k, 1-based, as Vicon names unlabelled trajectories).
void readC3dLabels(const ezc3d::c3d& c, size_t used, const std::string& path, MarkerFile& f) {
  f.labels = c.pointNames();
  if (f.labels.size() > used) {
    f.labels_beyond_used = f.labels.size() - used;
    f.labels.resize(used);
  }
  while (f.labels.size() < used) {
    f.labels.push_back("*" + std::to_string(f.labels.size() + 1));
    ++f.labels_made;
  }
  if (f.labels.size() > static_cast<size_t>(wire::kMaxMarkers)) {
    throw MarkerFileError(path + ": " + std::to_string(f.labels.size()) + " markers; a MOCAP frame holds at most " +
                          std::to_string(wire::kMaxMarkers));
  }
}
}  // namespace

MarkerFile readC3d(const std::string& path, const std::string& units_override) {
  MarkerFile f;
  // Every processor's image is rewritten as Intel (c3d_processor.hpp); the walk gives the data's layout and the
  // frames the file declares, and mocart reads the points from it itself. ezc3d reads the rest (rate, labels,
  // units, events) from forEzc3d's image: the parameters as ezc3d 1.7.2 can read them, no data (it would take the
  // header's or POINT:FRAMES' count, refuse a float POINT:FRAMES, read padding as frames, and swap the residual
  // and camera bytes).
  std::unique_ptr<TempC3d> params;
  std::vector<uint8_t> intel;
  c3d::ConversionReport layout;
  try {
    intel = c3d::toIntel(readBytes(path), &layout);
    params = std::make_unique<TempC3d>(c3d::forEzc3d(intel));
  } catch (const c3d::C3dFormatError& e) {
    throw MarkerFileError(path + ": " + e.what());
  }
  try {
    ezc3d::c3d c(params->path());
    f.rate_hz = c.header().frameRate();
    const auto& point = c.parameters().group("POINT");
    readC3dLabels(c, layout.points_per_frame, path, f);
    f.units = point.isParameter("UNITS") ? point.parameter("UNITS").valuesAsString().at(0) : "mm";
    while (!f.units.empty() && f.units.back() == ' ') f.units.pop_back();
    if (f.rate_hz > 0) readC3dPoints(intel, layout, unitScale(units_override == "auto" ? f.units : units_override), f);
    readC3dEvents(c, f);
  } catch (const MarkerFileError&) {
    throw;
  } catch (const std::exception& e) {
    throw MarkerFileError(path + ": " + e.what());
  }
  if (!(f.rate_hz > 0) || f.frames_m.empty()) throw MarkerFileError(path + ": no point data");
  return f;
}

}  // namespace mocart::drivers
