// Marker files recorded by mocap systems, read into frames (metres, the file's own axes): TRC (OpenSim, tab
// separated text) and C3D (via ezc3d). The mocap driver replays them as a live stream; the import, export and
// real-data tools read them. The names stay in mocart::drivers, where the tools' headers declare MarkerFile.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace mocart::drivers {

/// A marker's position (each coordinate) or residual in a frame where it was not seen.
inline constexpr double kNotSeen = std::numeric_limits<double>::quiet_NaN();

/// A gait event stored in a C3D file's EVENT group (heel strike, toe-off, ...), as the file names it.
struct MarkerEvent {
  std::string context;  ///< EVENT:CONTEXTS ("Left", "Right"); empty if the file has none (e.g. QTM: "LHS", "RTO")
  std::string label;    ///< EVENT:LABELS ("Foot Strike", "Foot Off", "LHS", "RTO", ...)
  double time_s = 0;    ///< from the file's first frame (times_s), s
};

struct MarkerFile {
  double rate_hz = 0;
  std::string units;  ///< as the file states (mm, m, cm)
  std::vector<std::string> labels;
  std::vector<double> times_s;                         ///< per frame, from 0
  std::vector<std::vector<Eigen::Vector3d>> frames_m;  ///< per frame, per marker; NaN = not seen
  std::vector<std::vector<double>> residuals_m;        ///< per frame, per marker; NaN unknown (C3D only)
  std::vector<MarkerEvent> events;                     ///< gait events (C3D only), in the file's order
  /// C3D only: labels beyond the file's points (POINT:LABELS... has more entries than POINT:USED): not markers,
  /// ignored; and points without a label, named *k (k = the point's 1-based index).
  size_t labels_beyond_used = 0, labels_made = 0;
};

class MarkerFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// TRC text (the whole file; path names it in errors); at most max_markers markers. Pure (marker_files.cpp).
MarkerFile parseTrc(const std::string& text, const std::string& path, const std::string& units_override,
                    size_t max_markers);
/// units_override: "auto" (the file's), "mm" or "m". Throws MarkerFileError with the file and line
/// (marker_file_io.cpp: the file is read, then parseTrc; C3D through ezc3d).
MarkerFile readTrc(const std::string& path, const std::string& units_override = "auto");
MarkerFile readC3d(const std::string& path, const std::string& units_override = "auto");
/// What a C3D's labels and points disagreed on, for reports: "" or e.g. "; 39 labels beyond POINT:USED ignored".
std::string labelNotes(const MarkerFile& f);
double unitScale(const std::string& units);  ///< to metres; throws MarkerFileError for unknown units

}  // namespace mocart::drivers
