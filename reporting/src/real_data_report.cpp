#include "mocart/reporting/real_data_report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace mocart::eval {

namespace {

using tools::real_data::Figure;
using tools::real_data::Section;

std::string num(double v) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  // Enough digits for metres, m/s and degrees alike.
  std::snprintf(b, sizeof b, std::abs(v) >= 100 ? "%.1f" : std::abs(v) >= 1 ? "%.3f" : "%.4f", v);
  return b;
}

/// value - reference, and the same as a percentage of the reference. A figure that is itself an error (reference
/// 0) or has no reference shows none.
std::string error(const Figure& f) {
  if (!std::isfinite(f.value) || !std::isfinite(f.reference) || f.reference == 0.0) return "-";
  const double d = f.value - f.reference;
  char b[64];
  std::snprintf(b, sizeof b, " (%+.2f %%)", 100.0 * d / std::abs(f.reference));
  return num(d) + b;
}

}  // namespace

std::string realDataMarkdown(const std::vector<Section>& sections) {
  std::ostringstream os;
  for (const Section& s : sections) {
    os << "### " << s.title << "\n\n";
    if (!s.figures.empty()) {
      os << "| data | figure | method | mocart | reference | error | unit | note |\n"
            "|---|---|---|---|---|---|---|---|\n";
      for (const Figure& f : s.figures) {
        os << "| " << f.dataset << " | " << f.metric << " | " << f.method << " | " << num(f.value) << " | "
           << num(f.reference) << " | " << error(f) << " | " << f.unit << " | " << f.note << " |\n";
      }
      os << "\n";
    }
    for (const std::string& k : s.skipped) os << "- skipped: " << k << "\n";
    if (!s.skipped.empty()) os << "\n";
  }
  return os.str();
}

std::string realDataText(const std::vector<Section>& sections) {
  std::ostringstream os;
  for (const Section& s : sections) {
    os << s.title << "\n";
    for (const Figure& f : s.figures) {
      os << "  " << f.dataset << ": " << f.metric << " [" << f.method << "] " << num(f.value) << " " << f.unit;
      // A figure that is itself an error (reference 0) or has no reference is shown alone.
      if (std::isfinite(f.reference) && f.reference != 0.0)
        os << " (reference " << num(f.reference) << ", error " << error(f) << ")";
      os << "\n";
    }
    for (const std::string& k : s.skipped) os << "  skipped: " << k << "\n";
  }
  return os.str();
}

nlohmann::json realDataJson(const std::vector<Section>& sections) {
  nlohmann::json out = nlohmann::json::array();
  for (const Section& s : sections) {
    nlohmann::json figs = nlohmann::json::array();
    for (const Figure& f : s.figures) {
      auto orNull = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
      figs.push_back({{"dataset", f.dataset},
                      {"metric", f.metric},
                      {"method", f.method},
                      {"value", orNull(f.value)},
                      {"reference", orNull(f.reference)},
                      {"unit", f.unit},
                      {"note", f.note}});
    }
    out.push_back({{"title", s.title}, {"figures", figs}, {"skipped", s.skipped}});
  }
  return out;
}

}  // namespace mocart::eval
