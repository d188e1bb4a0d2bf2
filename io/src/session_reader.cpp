#include "mocart/io/session_reader.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/errors.hpp"

#include <mocart/log_source_t.hpp>

#include <filesystem>
#include <system_error>
#include <utility>

namespace mocart::io {

namespace fs = std::filesystem;

namespace {
/// The source the log at path names in its first event ev (none if ev is not LOG_SOURCE), resolved and checked.
LogSource sourceOf(const std::string& path, const LogEventView& ev) {
  LogSource src;
  if (ev.channel != channels::kLogSource) return src;
  std::string why;
  const auto m = decode<log_source_t>(ev.data, ev.size, &why);
  if (!m) throw InputError(path + ": its first event, " + channels::kLogSource + ", does not decode: " + why);
  src.recorded = m->path;
  src.bytes = m->bytes;
  src.replaced = m->replaced;
  const fs::path p(m->path);
  src.path = (p.is_absolute() ? p : fs::path(path).parent_path() / p).lexically_normal().string();
  std::error_code ec;
  const auto size = fs::file_size(src.path, ec);
  if (ec) {
    throw InputError(path + ": " + channels::kLogSource + " names its input log '" + m->path + "' (" + src.path +
                     "), which cannot be read (" + ec.message() +
                     "): keep it where it was, or run mocart-offline again (--with-inputs copies the input in)");
  }
  if (static_cast<int64_t>(size) != m->bytes) {
    throw InputError(path + ": " + channels::kLogSource + " names its input log '" + src.path + "' of " +
                     std::to_string(m->bytes) + " bytes, but it has " + std::to_string(size) +
                     " now: not the log it was computed from");
  }
  return src;
}
}  // namespace

LogSource logSource(const std::string& path) {
  LogReader r(path);
  LogEventView ev;
  return r.next(ev) ? sourceOf(path, ev) : LogSource{};
}

/// One log of the merge and its next event, if it has one.
struct SessionReader::Side {
  explicit Side(const std::string& path, bool drop) : reader(path), drop_estimator(drop) {}
  LogReader reader;
  bool drop_estimator;  ///< leave out the estimator's channels (the input's, replaced)
  LogEventView ev;
  bool has = false;
};

SessionReader::SessionReader(const std::string& path) {
  log_ = std::make_unique<Side>(path, false);
  fill(*log_);
  if (log_->has) source_ = sourceOf(path, log_->ev);  // its first event, read once
  if (!source_.path.empty()) input_ = std::make_unique<Side>(source_.path, source_.replaced);
  if (input_) fill(*input_);
  source_next_ = input_ != nullptr;
}

SessionReader::~SessionReader() = default;

bool SessionReader::fill(Side& s) {
  while ((s.has = s.reader.next(s.ev))) {
    if (!s.drop_estimator || !channels::isEstimatorChannel(s.ev.channel)) break;
  }
  return s.has;
}

bool SessionReader::next(LogEventView& ev) {
  if (emitted_) fill(*emitted_);
  emitted_ = nullptr;
  // LOG_SOURCE first; then the input's event first on equal times (an output is written with the time of the input
  // that produced it).
  const bool source = std::exchange(source_next_, false);
  if (!source && input_ && input_->has && (!log_->has || input_->ev.timestamp_us <= log_->ev.timestamp_us)) {
    emitted_ = input_.get();
  } else if (log_->has) {
    emitted_ = log_.get();
  } else {
    return false;
  }
  ev = emitted_->ev;
  return true;
}

bool SessionReader::next(LogEvent& ev) {
  LogEventView v;
  if (!next(v)) return false;
  ev.event_number = v.event_number;
  ev.timestamp_us = v.timestamp_us;
  ev.channel.assign(v.channel);
  ev.data.assign(v.data, v.data + v.size);
  ev.offset = v.offset;
  return true;
}

const std::string& SessionReader::path() const { return log_->reader.path(); }

LogReadStats SessionReader::stats() const {
  LogReadStats s = log_->reader.stats();
  if (!input_) return s;
  const LogReadStats& i = input_->reader.stats();
  s.events += i.events;
  s.bytes += i.bytes;
  s.resyncs += i.resyncs;
  s.skipped_bytes += i.skipped_bytes;
  if (!s.truncated && i.truncated) s.truncated_at = i.truncated_at;
  s.truncated = s.truncated || i.truncated;
  return s;
}

int64_t SessionReader::position() const { return log_->reader.position() + (input_ ? input_->reader.position() : 0); }

int64_t SessionReader::fileSize() const {
  return std::max<int64_t>(log_->reader.fileSize(), 0) + (input_ ? std::max<int64_t>(input_->reader.fileSize(), 0) : 0);
}

std::string SessionReader::damageReport() const {
  std::string out = log_->reader.damageReport();
  if (!input_) return out;
  const std::string in = input_->reader.damageReport();
  if (in.empty()) return out;
  return (out.empty() ? "" : out + "; ") + "its input " + source_.path + ": " + in;
}

}  // namespace mocart::io
