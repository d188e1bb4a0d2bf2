// How the report sections write numbers: one rule for every table, so a figure reads the same in each.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace mocart::reporting {

/// v with prec decimals, "-" when it is not finite (a figure that could not be computed).
inline std::string fixed(double v, int prec = 2) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

/// One number in a printf format of one conversion ("%.3g", "%+.2f").
inline std::string formatted(const char* format, double v) {
  char b[64];
  std::snprintf(b, sizeof b, format, v);
  return b;
}

}  // namespace mocart::reporting
