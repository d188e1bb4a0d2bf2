// KVH DSP-3000 ASCII output (38400 Bd 8-N-1, 100 lines/s): "<spaces><value><spaces><status>\r\n", status 1 valid.
// The value is rate (deg/s), incremental angle (deg) or integrated angle (deg), chosen with the device's
// single-letter commands R, A, P; Z zeroes the integrated angle. Pure parser: bytes in, lines out.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace mocart::drivers {

enum class Dsp3000Mode { kRate, kIncremental, kIntegrated };

/// The command that selects a mode, and the zero command (bytes to write to the device).
const char* dsp3000Command(Dsp3000Mode m);
inline constexpr const char* kDsp3000Zero = "Z";

struct Dsp3000Line {
  double value = 0.0;  ///< deg/s or deg, by mode
  bool valid = false;
  size_t bytes_after = 0;
  /// Output slots since the previous good line, this one included: 1, plus the slots of the bad lines and garbage
  /// between them (a bad line still occupied its slot on the wire; a longer run of bytes counts as
  /// round(bytes / typical line length) slots, so two lines merged by a lost line end count as two).
  int64_t slots = 1;
};

struct Dsp3000Counters {
  int64_t lines = 0;          ///< good lines
  int64_t bad_lines = 0;      ///< lines that do not parse (counted, skipped)
  int64_t skipped_bytes = 0;  ///< the partial line at start-up and overlong garbage
};

class Dsp3000Parser {
 public:
  static constexpr size_t kMaxLine = 64;
  void feed(const uint8_t* data, size_t n, std::vector<Dsp3000Line>& out);
  const Dsp3000Counters& counters() const { return c_; }
  /// A new connection: drop any partial line and skip the first (partial) one again.
  void reset() {
    line_.clear();
    synced_ = false;
    lost_slots_ = 0;
    lost_bytes_ = 0;
  }

 private:
  bool parseLine(const std::string& s, Dsp3000Line& out) const;
  void lose(size_t bytes, bool whole_line);
  std::string line_;
  double typical_len_ = 0;  // bytes of a good line with its line end (running mean)
  int64_t lost_slots_ = 0;  // slots of bad lines since the last good line
  size_t lost_bytes_ = 0;   // garbage bytes without a line end since the last good line
  bool synced_ = false;     // the first (probably partial) line is skipped
  Dsp3000Counters c_;
};

}  // namespace mocart::drivers
