// A log read as a session: the log itself and, when it is mocart-offline's output without its input (a LOG_SOURCE
// event first: lcmtypes/mocart/log_source_t.lcm), the input log it names, merged into one stream in time order:
// LOG_SOURCE first, then on equal times the input's events before the log's: every channel's events as mocart-offline
// --with-inputs writes them (at one instant the copy puts an input's outputs right after it, the merge every input
// of the instant first). The input's estimator channels are left out when the output replaced them. Every reader that
// needs a session's inputs and outputs (session_log: mocart-eval, -export, -calibrate; the vibration report) reads
// through it.
#pragma once

#include "mocart/logio.hpp"

#include <memory>
#include <string>

namespace mocart::io {

/// The input a log names in its LOG_SOURCE event, resolved; path "" when the log names none.
struct LogSource {
  std::string path;      ///< the input, resolved against the log's folder
  std::string recorded;  ///< the path as the log records it
  int64_t bytes = 0;     ///< the input's size when mocart-offline read it
  bool replaced = true;  ///< the input's estimator channels are left out
};

/// The LOG_SOURCE of the log at path (its first event), resolved; path "" when it has none. Throws InputError when
/// it names an input that is missing or has another size than when it was read.
LogSource logSource(const std::string& path);

class SessionReader {
 public:
  /// Throws InputError (exit 3) when the log cannot be opened, or names an input that is missing or changed.
  explicit SessionReader(const std::string& path);
  ~SessionReader();
  SessionReader(const SessionReader&) = delete;
  SessionReader& operator=(const SessionReader&) = delete;

  /// The next event of the merged stream; false at the end of both (or at a truncated tail: see damageReport()).
  bool next(LogEvent& ev);
  /// The same without a copy: valid until the next call.
  bool next(LogEventView& ev);

  const std::string& path() const;
  /// The input read with it; "" when the log names none.
  const std::string& sourcePath() const { return source_.path; }
  /// Both logs' counts summed.
  LogReadStats stats() const;
  /// Bytes consumed so far and in all, both logs: for progress.
  int64_t position() const;
  int64_t fileSize() const;
  /// Each log's damage, named ("" if none).
  std::string damageReport() const;

 private:
  struct Side;
  bool fill(Side& s);
  LogSource source_;
  std::unique_ptr<Side> log_, input_;
  Side* emitted_ = nullptr;   ///< the side whose pending event the caller holds (advanced at the next call)
  bool source_next_ = false;  ///< the log's LOG_SOURCE is still to come (it goes first)
};

}  // namespace mocart::io
