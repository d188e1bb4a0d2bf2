#include "mocart/core/fixed_markers.hpp"

#include <set>
#include <stdexcept>

namespace mocart {

std::vector<FixedMarker> parseSurvey(const std::string& text) {
  std::vector<FixedMarker> out;
  std::set<std::string> seen;
  int lineno = 0;
  bool header_allowed = true;
  for (size_t pos = 0; pos < text.size();) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> fields;
    for (size_t from = 0;;) {
      const size_t comma = line.find(',', from);
      const std::string f = line.substr(from, comma == std::string::npos ? std::string::npos : comma - from);
      const size_t a = f.find_first_not_of(" \t"), b = f.find_last_not_of(" \t");
      fields.push_back(a == std::string::npos ? "" : f.substr(a, b - a + 1));
      if (comma == std::string::npos) break;
      from = comma + 1;
    }
    const std::string where = "line " + std::to_string(lineno);
    if (fields.size() != 4) throw std::invalid_argument(where + ": expected label,x_m,y_m,z_m");
    FixedMarker m;
    m.label = fields[0];
    bool numbers = true;
    for (int i = 0; i < 3; ++i) {
      try {
        size_t used = 0;
        m.world_m(i) = std::stod(fields[static_cast<size_t>(i) + 1], &used);
        numbers = numbers && used == fields[static_cast<size_t>(i) + 1].size() && std::isfinite(m.world_m(i));
      } catch (const std::exception&) {
        numbers = false;
      }
    }
    if (!numbers) {
      if (header_allowed) {
        header_allowed = false;
        continue;
      }
      throw std::invalid_argument(where + ": expected label,x_m,y_m,z_m with three finite numbers (m)");
    }
    header_allowed = false;
    if (m.label.empty()) throw std::invalid_argument(where + ": empty label");
    if (!seen.insert(m.label).second) throw std::invalid_argument(where + ": label '" + m.label + "' listed twice");
    out.push_back(std::move(m));
  }
  return out;
}

std::string formatSurvey(const std::vector<FixedMarker>& markers) {
  std::string out = "label,x_m,y_m,z_m\n";
  for (const FixedMarker& m : markers) {  // to_string: fixed, 6 decimals (1 um)
    out += m.label + "," + std::to_string(m.world_m.x()) + "," + std::to_string(m.world_m.y()) + "," +
           std::to_string(m.world_m.z()) + "\n";
  }
  return out;
}

}  // namespace mocart
