// Arithmetic on stamps, counts and sequence numbers that come from the wire: saturating, never undefined.
// Pure and header-only.
#pragma once

#include <cstdint>
#include <limits>

namespace mocart {

/// a - b, clamped to the int64 range.
inline int64_t satSub(int64_t a, int64_t b) {
  int64_t r;
  if (__builtin_sub_overflow(a, b, &r))
    return b < 0 ? std::numeric_limits<int64_t>::max() : std::numeric_limits<int64_t>::min();
  return r;
}

/// a + b, clamped to the int64 range.
inline int64_t satAdd(int64_t a, int64_t b) {
  int64_t r;
  if (__builtin_add_overflow(a, b, &r))
    return b > 0 ? std::numeric_limits<int64_t>::max() : std::numeric_limits<int64_t>::min();
  return r;
}

/// |a - b| without overflow.
inline uint64_t absDiff(int64_t a, int64_t b) {
  return a >= b ? static_cast<uint64_t>(a) - static_cast<uint64_t>(b)
                : static_cast<uint64_t>(b) - static_cast<uint64_t>(a);
}

/// |a - b| saturated to INT64_MAX.
inline int64_t satAbsDiff(int64_t a, int64_t b) {
  const int64_t d = satSub(a, b);
  if (d == std::numeric_limits<int64_t>::min()) return std::numeric_limits<int64_t>::max();
  return d < 0 ? -d : d;
}

/// A double rounded toward zero into int64, saturated (converting an out-of-range double is UB otherwise); NaN gives 0.
inline int64_t satFromDouble(double v) {
  if (!(v == v)) return 0;
  if (v >= 9.2233720368547748e18) return std::numeric_limits<int64_t>::max();
  if (v <= -9.2233720368547758e18) return std::numeric_limits<int64_t>::min();
  return static_cast<int64_t>(v);
}

/// Seconds to microseconds, saturated (configured windows may be large).
inline int64_t secondsToUs(double s) { return satFromDouble(s * 1e6); }

/// Microseconds difference a - b in seconds, saturating.
inline double usToSeconds(int64_t a_minus_b) { return static_cast<double>(a_minus_b) * 1e-6; }

}  // namespace mocart
