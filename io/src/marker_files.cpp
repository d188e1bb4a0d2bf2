#include "mocart/io/marker_files.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace mocart::drivers {

namespace {

/// std::getline over a string: lines split at '\n' (a last line without one counts; no empty line after a final one).
class Lines {
 public:
  explicit Lines(const std::string& t) : t_(t) {}
  bool next(std::string& line) {
    if (pos_ >= t_.size()) return false;
    const size_t end = std::min(t_.find('\n', pos_), t_.size());
    line.assign(t_, pos_, end - pos_);
    pos_ = end + 1;
    return true;
  }

 private:
  const std::string& t_;
  size_t pos_ = 0;
};

std::vector<std::string> splitTabs(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == '\t') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}
}  // namespace

double unitScale(const std::string& u) {
  if (u == "mm") return 1e-3;
  if (u == "cm") return 1e-2;
  if (u == "m") return 1.0;
  throw MarkerFileError("unknown length unit '" + u + "' (expected mm, cm or m)");
}

MarkerFile parseTrc(const std::string& text, const std::string& path, const std::string& units_override,
                    size_t max_markers) {
  Lines in(text);
  std::string l1, l2, l3, l4, l5;
  if (!in.next(l1) || !in.next(l2) || !in.next(l3) || !in.next(l4) || !in.next(l5)) {
    throw MarkerFileError(path + ": a TRC file has 5 header lines");
  }
  if (l1.rfind("PathFileType", 0) != 0) throw MarkerFileError(path + ": line 1: not a TRC file (no PathFileType)");
  const auto keys = splitTabs(l2), vals = splitTabs(l3);
  MarkerFile f;
  size_t n_markers = 0;
  for (size_t i = 0; i < keys.size() && i < vals.size(); ++i) {
    if (keys[i] == "DataRate") f.rate_hz = std::atof(vals[i].c_str());
    if (keys[i] == "Units") f.units = vals[i];
    if (keys[i] == "NumMarkers") {
      const long long v = std::strtoll(vals[i].c_str(), nullptr, 10);  // (atoi is undefined when out of range)
      n_markers = v > 0 ? static_cast<size_t>(std::min<long long>(v, 1LL << 40)) : 0;
    }
  }
  if (!(f.rate_hz > 0)) throw MarkerFileError(path + ": line 3: no positive DataRate");
  const auto names = splitTabs(l4);  // Frame# Time name "" "" name ...
  for (size_t i = 2; i < names.size(); i += 3) {
    if (!names[i].empty()) f.labels.push_back(names[i]);
  }
  if (f.labels.size() > max_markers) {
    throw MarkerFileError(path + ": line 4: " + std::to_string(f.labels.size()) +
                          " markers; a MOCAP frame holds at most " + std::to_string(max_markers));
  }
  if (n_markers && f.labels.size() != n_markers) {
    throw MarkerFileError(path + ": line 4: " + std::to_string(f.labels.size()) + " marker names, NumMarkers says " +
                          std::to_string(n_markers));
  }
  const double scale = unitScale(units_override == "auto" ? f.units : units_override);
  std::string line;
  int lineno = 5;
  while (in.next(line)) {
    ++lineno;
    if (line.empty() || line == "\r") {
      if (f.frames_m.empty()) continue;  // blank lines between the header and the data
      break;                             // an empty line after the data ends it
    }
    const auto c = splitTabs(line);
    if (c.size() < 2) throw MarkerFileError(path + ": line " + std::to_string(lineno) + ": too few columns");
    f.times_s.push_back(std::atof(c[1].c_str()));
    std::vector<Eigen::Vector3d> pts(f.labels.size(), Eigen::Vector3d::Constant(kNotSeen));
    for (size_t m = 0; m < f.labels.size(); ++m) {
      const size_t k = 2 + 3 * m;
      if (k + 2 < c.size() && !c[k].empty() && !c[k + 1].empty() && !c[k + 2].empty()) {
        pts[m] =
            Eigen::Vector3d(std::atof(c[k].c_str()), std::atof(c[k + 1].c_str()), std::atof(c[k + 2].c_str())) * scale;
      }
    }
    f.frames_m.push_back(std::move(pts));
    f.residuals_m.emplace_back(f.labels.size(), kNotSeen);
  }
  if (f.frames_m.empty()) throw MarkerFileError(path + ": no data rows");
  if (!f.times_s.empty()) {
    const double t0 = f.times_s.front();
    for (double& t : f.times_s) t -= t0;
  }
  return f;
}

std::string labelNotes(const MarkerFile& f) {
  std::string s;
  if (f.labels_beyond_used) s += "; " + std::to_string(f.labels_beyond_used) + " labels beyond POINT:USED ignored";
  if (f.labels_made) s += "; " + std::to_string(f.labels_made) + " unlabelled points named *k";
  return s;
}

}  // namespace mocart::drivers
