#include "dsp3000.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace mocart::drivers {

const char* dsp3000Command(Dsp3000Mode m) {
  switch (m) {
    case Dsp3000Mode::kRate: return "R";
    case Dsp3000Mode::kIncremental: return "A";
    case Dsp3000Mode::kIntegrated: return "P";
  }
  return "R";
}

bool Dsp3000Parser::parseLine(const std::string& s, Dsp3000Line& out) const {
  const char* p = s.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(p, &end);
  if (end == p || errno != 0 || !std::isfinite(v)) return false;
  p = end;
  if (*p != ' ' && *p != '\t') return false;  // value and status are separated by spaces
  const long st = std::strtol(p, &end, 10);
  if (end == p) return false;
  while (*end == ' ' || *end == '\t' || *end == '\r') ++end;
  if (*end != '\0' || (st != 0 && st != 1)) return false;
  out.value = v;
  out.valid = st == 1;
  return true;
}

void Dsp3000Parser::lose(size_t bytes, bool whole_line) {
  // Bytes that are not a good line still took their time on the wire: count the output slots they occupied.
  lost_bytes_ += bytes;
  if (!whole_line) return;
  int64_t slots = 1;
  if (typical_len_ > 0) slots = std::max<int64_t>(1, std::llround(static_cast<double>(lost_bytes_) / typical_len_));
  lost_slots_ += slots;
  lost_bytes_ = 0;
}

void Dsp3000Parser::feed(const uint8_t* data, size_t n, std::vector<Dsp3000Line>& out) {
  for (size_t i = 0; i < n; ++i) {
    const char ch = static_cast<char>(data[i]);
    if (ch == '\n') {
      if (synced_) {
        Dsp3000Line l;
        if (parseLine(line_, l)) {
          const double len = static_cast<double>(line_.size() + 1);
          typical_len_ = typical_len_ > 0 ? typical_len_ + (len - typical_len_) / 16 : len;
          if (lost_bytes_ > 0) {  // garbage without a line end, then this good line
            lost_slots_ += std::llround(static_cast<double>(lost_bytes_) / typical_len_);
            lost_bytes_ = 0;
          }
          l.bytes_after = n - i - 1;
          l.slots = 1 + lost_slots_;
          lost_slots_ = 0;
          out.push_back(l);
          ++c_.lines;
        } else {
          ++c_.bad_lines;
          lose(line_.size() + 1, true);
        }
      } else {
        c_.skipped_bytes += static_cast<int64_t>(line_.size() + 1);
        lose(line_.size() + 1, true);  // the rest of the garbage (or the partial line at start-up)
        synced_ = true;
      }
      line_.clear();
    } else if (line_.size() >= kMaxLine) {
      // No line is this long: garbage. Drop it and wait for the next line end.
      c_.skipped_bytes += static_cast<int64_t>(line_.size());
      lose(line_.size(), false);
      line_.clear();
      synced_ = false;
    } else {
      line_.push_back(ch);
    }
  }
}

}  // namespace mocart::drivers
