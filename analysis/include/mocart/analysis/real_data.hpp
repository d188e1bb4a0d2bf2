// Figures measured on real recordings that nobody here made (../shared/data): one section per kind of data, each
// figure with what it is compared against. mocart-eval's real-data section prints them; a missing file is a skipped
// line, never a silent gap.
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace mocart::tools::real_data {

struct Figure {
  std::string dataset;  ///< the file it came from, relative to the data folder
  std::string metric;   ///< what was measured, e.g. "belt speed, live filter"
  std::string method;   ///< mocart method name (registry) or a tool's name
  double value = std::numeric_limits<double>::quiet_NaN();
  double reference = std::numeric_limits<double>::quiet_NaN();  ///< the truth it is compared with (NaN if none)
  std::string unit;
  std::string note;  ///< how the reference was obtained, or what to read into the figure
};

struct Section {
  std::string title;
  std::vector<Figure> figures;
  std::vector<std::string> skipped;  ///< one line per dataset that was absent or unreadable, with the reason
};

}  // namespace mocart::tools::real_data
