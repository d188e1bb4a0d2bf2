// mocart-c3d's logic (mocart/io/c3d.hpp).
#include "mocart/io/c3d.hpp"

#include "mocart/io/c3d_processor.hpp"
#include "mocart/io/marker_files.hpp"
#include "mocart/process.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

namespace mocart::tools::c3dtool {

namespace c3d = mocart::io::c3d;

namespace {
std::vector<uint8_t> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open");
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

c3d::ConversionReport convertOrThrow(const std::string& path, const std::vector<uint8_t>& image,
                                     std::vector<uint8_t>* out) {
  c3d::ConversionReport rep;
  try {
    auto converted = c3d::toIntel(image, &rep);
    if (out) *out = std::move(converted);
  } catch (const c3d::C3dFormatError& e) {
    throw InputError(path + ": " + e.what());
  }
  return rep;
}

std::string reportText(const c3d::ConversionReport& r) {
  std::ostringstream o;
  o << "processor: " << c3d::processorName(r.from) << " (" << static_cast<int>(r.from) << ")\n";
  o << "parameters: " << r.groups << " groups, " << r.parameters << " parameters, " << r.parameter_values
    << " int16/float values\n";
  o << "data: " << (r.float_data ? "float" : "int16") << ", " << r.points_per_frame << " points and "
    << r.analog_per_frame << " analog words per frame, " << r.frames << " whole frames, " << r.data_words << " words\n";
  o << "frames declared: " << r.declared_frames << " (" << r.frames_from << "), the first numbered " << r.first_frame
    << "; read: " << c3d::framesToRead(r) << "\n";
  o << "bytes outside the sections (copied unchanged): " << r.bytes_unchanged << "\n";
  for (const auto& n : r.notes) o << "note: " << n << "\n";
  return o.str();
}

drivers::MarkerFile read(const std::string& path) {
  try {
    return drivers::readC3d(path, "auto");
  } catch (const drivers::MarkerFileError& e) {
    throw InputError(e.what());
  }
}

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}
}  // namespace

std::string info(const std::string& path) {
  const auto image = readBytes(path);
  const auto rep = convertOrThrow(path, image, nullptr);
  const auto f = read(path);
  std::ostringstream o;
  o << "file: " << path << " (" << image.size() << " bytes)\n" << reportText(rep);
  size_t seen = 0, samples = 0;
  for (const auto& fr : f.frames_m) {
    for (const auto& p : fr) {
      ++samples;
      if (!std::isnan(p.x())) ++seen;
    }
  }
  o << "frames: " << f.frames_m.size() << " at " << num(f.rate_hz) << " Hz ("
    << num(f.frames_m.empty() ? 0.0 : static_cast<double>(f.frames_m.size()) / f.rate_hz) << " s)\n";
  o << "units: " << f.units << "\n";
  o << "markers: " << f.labels.size() << " (" << seen << " of " << samples << " samples seen" << drivers::labelNotes(f)
    << ")";
  for (size_t i = 0; i < f.labels.size(); ++i) o << (i ? ", " : ": ") << f.labels[i];
  o << "\n";
  o << "events: " << f.events.size() << "\n";
  for (const auto& e : f.events) {
    char t[32];
    std::snprintf(t, sizeof t, "%.4f", e.time_s);
    o << "  " << t << " s  " << (e.context.empty() ? "-" : e.context) << "  " << e.label << "\n";
  }
  return o.str();
}

std::string toIntel(const std::string& in, const std::string& out) {
  const auto image = readBytes(in);
  std::vector<uint8_t> converted;
  const auto rep = convertOrThrow(in, image, &converted);
  std::ofstream f(out, std::ios::binary);
  f.write(reinterpret_cast<const char*>(converted.data()), static_cast<std::streamsize>(converted.size()));
  if (!f.flush()) throw std::runtime_error(out + ": cannot write");
  return reportText(rep) + "written: " + out + " (Intel, " + std::to_string(converted.size()) + " bytes)\n";
}

std::string dump(const std::string& path) {
  const auto f = read(path);
  std::ostringstream o;
  o << "rate " << num(f.rate_hz) << "\nunits " << f.units << "\n";
  for (const auto& l : f.labels) o << "label " << l << "\n";
  for (const auto& e : f.events) o << "event " << num(e.time_s) << " " << e.context << " | " << e.label << "\n";
  for (size_t i = 0; i < f.frames_m.size(); ++i) {
    o << "frame " << i << " " << num(f.times_s[i]) << "\n";
    for (size_t m = 0; m < f.frames_m[i].size(); ++m) {
      const auto& p = f.frames_m[i][m];
      o << m << " " << num(p.x()) << " " << num(p.y()) << " " << num(p.z()) << " " << num(f.residuals_m[i][m]) << "\n";
    }
  }
  return o.str();
}

}  // namespace mocart::tools::c3dtool
