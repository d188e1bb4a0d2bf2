#include "mocart/progress.hpp"

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace mocart {

namespace progress {

namespace {
std::string printf1(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
bool isWhole(double v) { return std::isfinite(v) && std::fabs(v - std::round(v)) < 1e-9 && std::fabs(v) < 1e15; }
}  // namespace

std::string formatElapsed(double s) {
  if (!std::isfinite(s) || s < 0) s = 0;
  if (s < 59.95) return printf1("%.1f s", s);
  const long t = std::lround(s);
  if (t < 3600) return std::to_string(t / 60) + " min " + std::to_string(t % 60) + " s";
  return std::to_string(t / 3600) + " h " + std::to_string((t % 3600) / 60) + " min";
}

std::string formatEta(double s) {
  if (!std::isfinite(s) || s < 0) s = 0;
  if (s < 59.5) return "~" + std::to_string(std::max(1L, static_cast<long>(std::ceil(s)))) + " s";
  const long m = std::lround(s / 60.0);
  if (m < 60) return "~" + std::to_string(m) + " min";
  return "~" + std::to_string(m / 60) + " h " + std::to_string(m % 60) + " min";
}

std::string formatAmount(double v, bool whole) {
  if (!std::isfinite(v)) return "?";
  return whole ? printf1("%.0f", v) : printf1("%.1f", v);
}

std::string formatLine(const std::string& what, double done, double total, double elapsed_s, const std::string& unit) {
  const std::string u = unit.empty() ? "" : " " + unit;
  const std::string head = "[" + what + "] ";
  if (!(total > 0) || !std::isfinite(total)) {
    return head + formatAmount(done, isWhole(done)) + u + ", " + formatElapsed(elapsed_s);
  }
  const bool whole = isWhole(total) && isWhole(done);
  const double frac = std::clamp(std::isfinite(done) ? done / total : 0.0, 0.0, 1.0);
  std::string s = head + std::to_string(static_cast<int>(std::floor(frac * 100.0))) + " % (" +
                  formatAmount(done, whole) + " of " + formatAmount(total, whole) + u + ", " + formatElapsed(elapsed_s);
  if (frac > 0 && frac < 1 && elapsed_s > 0) s += ", " + formatEta(elapsed_s * (1 - frac) / frac) + " left";
  return s + ")";
}

std::string formatDone(const std::string& what, double done, double total, double elapsed_s, const std::string& unit) {
  const bool whole = isWhole(done) && (!(total > 0) || isWhole(total));
  return "[" + what + "] done: " + formatAmount(done, whole) + (unit.empty() ? "" : " " + unit) + " in " +
         formatElapsed(elapsed_s);
}

bool enabledBy(const char* v) { return !(v && std::strcmp(v, "0") == 0); }
bool alwaysFinalBy(const char* v) { return v && std::strcmp(v, "1") == 0; }

}  // namespace progress

Progress::Progress(std::string what, double total, std::string unit)
    : Progress(std::move(what), total, std::move(unit), Options{}) {}

Progress::Progress(std::string what, double total, std::string unit, Options opt)
    : what_(std::move(what)), unit_(std::move(unit)), total_(total), opt_(std::move(opt)) {
  if (opt_.enabled < 0) {
    const char* env = std::getenv("MOCART_PROGRESS");
    enabled_ = progress::enabledBy(env);
    if (progress::alwaysFinalBy(env)) opt_.quiet_below_s = 0;
  } else {
    enabled_ = opt_.enabled != 0;
  }
  tty_ = opt_.tty < 0 ? isatty(STDERR_FILENO) == 1 : opt_.tty != 0;
  if (!opt_.now_s) {
    opt_.now_s = [] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    };
  }
  if (!opt_.write) {
    opt_.write = [](const std::string& s) {
      std::fputs(s.c_str(), stderr);
      std::fflush(stderr);
    };
  }
  start_ = last_ = opt_.now_s();
}

Progress::~Progress() {
  if (enabled_ && tty_ && printed_ && !finished_) {
    try {
      opt_.write("\n");
    } catch (...) {  // NOLINT(bugprone-empty-catch): never throw from a destructor
    }
  }
}

void Progress::emit(const std::string& line, bool final) {
  if (tty_) {
    // Redraw in place; pad with spaces over a longer previous line.
    std::string s = "\r" + line;
    if (line.size() < last_len_) s += std::string(last_len_ - line.size(), ' ');
    last_len_ = line.size();
    opt_.write(final ? s + "\n" : s);
  } else {
    opt_.write(line + "\n");
  }
  printed_ = true;
}

void Progress::update(double done) {
  done_ = done;
  if (!enabled_ || finished_) return;
  const double now = opt_.now_s();
  if (now - last_ < (tty_ ? opt_.tty_period_s : opt_.line_period_s)) return;
  last_ = now;
  emit(progress::formatLine(what_, done, total_, now - start_, unit_), false);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  const double el = opt_.now_s() - start_;
  if (!printed_ && el < opt_.quiet_below_s) return;
  emit(progress::formatDone(what_, done_, total_, el, unit_), true);
}

}  // namespace mocart
