// Progress of a long command: one line on stderr, "[what] 42 % (12.3 of 29.1 MB, 3.1 s, ~4 s left)".
// On a terminal the line is redrawn in place (\r) at most every 0.5 s; otherwise (a pipe, a log file) a new line at
// most every 5 s. MOCART_PROGRESS=0 in the environment silences it. Never on stdout, so a command's output is the
// same with and without it. Use it in any loop that can run longer than a second or two (docs/contributing.md).
#pragma once

#include <functional>
#include <string>

namespace mocart {

namespace progress {

/// "3.1 s" below a minute, "1 min 10 s" below an hour, "2 h 5 min" beyond. Negative or non-finite: "0.0 s".
std::string formatElapsed(double seconds);
/// The estimate of what is left, rounded up: "~4 s", "~2 min", "~1 h 10 min".
std::string formatEta(double seconds);
/// A quantity: whole numbers without decimals when whole is true ("12"), else one decimal ("12.3").
std::string formatAmount(double v, bool whole);
/// The line for done of total (in unit) after elapsed_s: "[what] 42 % (12.3 of 29.1 MB, 3.1 s, ~4 s left)".
/// total <= 0: unknown, "[what] 12.3 MB, 3.1 s" (no percent, no estimate). The estimate assumes a constant rate and
/// is left out until something is done. Whole numbers are printed without decimals when total and done are whole.
std::string formatLine(const std::string& what, double done, double total, double elapsed_s, const std::string& unit);
/// The final line: "[what] done: 29.1 MB in 3.4 s".
std::string formatDone(const std::string& what, double done, double total, double elapsed_s, const std::string& unit);
/// Whether progress is shown, from the value of MOCART_PROGRESS (nullptr: not set = shown; "0" = silenced).
bool enabledBy(const char* env_value);
/// MOCART_PROGRESS=1: the final line even for a command that took under a second and showed nothing (for tests).
bool alwaysFinalBy(const char* env_value);

}  // namespace progress

class Progress {
 public:
  /// Where and when to print; the defaults are the real ones (tests inject theirs).
  struct Options {
    int enabled = -1;               ///< -1: from MOCART_PROGRESS (and =1 sets quiet_below_s to 0); 0: silent; 1: shown
    int tty = -1;                   ///< -1: isatty(stderr); 0: a new line every line_period_s; 1: redraw
    std::function<double()> now_s;  ///< a monotonic clock in seconds (default: steady_clock)
    std::function<void(const std::string&)> write;  ///< the sink (default: stderr, flushed)
    double tty_period_s = 0.5;                      ///< at most one redraw per this, on a terminal
    double line_period_s = 5.0;                     ///< at most one line per this, otherwise
    double quiet_below_s = 1.0;                     ///< finish() prints nothing if nothing was shown and it took less
  };

  /// total <= 0: unknown (no percent, no estimate).
  Progress(std::string what, double total, std::string unit);
  Progress(std::string what, double total, std::string unit, Options opt);
  /// Ends a redrawn line (a newline) if finish() was not called, so what follows starts on its own line.
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// done so far (in unit); prints at most every 0.5 s (\r on a TTY), a new line every 5 s otherwise.
  void update(double done);
  /// The final line ("[what] done: 29.1 MB in 3.4 s"), unless nothing was shown and it took under a second. Once.
  void finish();
  /// As finish() with the final amount.
  void finish(double done) {
    done_ = done;
    finish();
  }
  void setTotal(double total) { total_ = total; }
  bool shown() const { return printed_; }

 private:
  void emit(const std::string& line, bool final);

  std::string what_, unit_;
  double total_ = 0, done_ = 0;
  Options opt_;
  bool enabled_ = true, tty_ = false, printed_ = false, finished_ = false;
  double start_ = 0, last_ = 0;
  size_t last_len_ = 0;
};

}  // namespace mocart
