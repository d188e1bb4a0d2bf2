#include "mocart/logio.hpp"

#include "mocart/core/bytes.hpp"
#include "mocart/process.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace mocart {

namespace {
constexpr uint32_t kSync = 0xEDA1DA01u;
constexpr int kHeader = 28;
constexpr int32_t kMaxChannel = 1024;            // LCM itself allows 63; be lenient with foreign logs
constexpr int32_t kMaxData = 256 * 1024 * 1024;  // LCM's largest message

int64_t be64s(const uint8_t* p) { return static_cast<int64_t>(be64(p)); }
}  // namespace

LogReader::LogReader(const std::string& path) : path_(path) {
  f_ = std::fopen(path.c_str(), "rb");
  if (!f_) throw InputError("cannot open log '" + path + "': " + std::strerror(errno));
}

LogReader::~LogReader() {
  if (f_) std::fclose(f_);
}

int64_t LogReader::fileSize() const {
  struct stat st {};
  return fstat(fileno(f_), &st) == 0 ? static_cast<int64_t>(st.st_size) : -1;
}

bool LogReader::next(LogEvent& ev) {
  uint8_t h[kHeader];
  for (;;) {
    if (fseeko(f_, static_cast<off_t>(pos_), SEEK_SET) != 0) return false;
    const size_t got = std::fread(h, 1, kHeader, f_);
    if (got == 0) return false;  // clean end
    if (got < kHeader) {
      stats_.truncated = true;
      stats_.truncated_at = pos_;
      return false;
    }
    const uint32_t sync = be32(h);
    const int32_t clen = static_cast<int32_t>(be32(h + 20));
    const int32_t dlen = static_cast<int32_t>(be32(h + 24));
    if (sync != kSync || clen <= 0 || clen > kMaxChannel || dlen < 0 || dlen > kMaxData) {
      // Corrupt: look for the next sync word after this byte, a block at a time (a seek and a read per byte made a
      // damaged log of a few MB take minutes).
      ++stats_.resyncs;
      if (!resync()) return false;
      continue;
    }
    // Allocate only what the file holds: a length beyond the end is a truncated tail (or a corrupt header that
    // happens to pass the checks above), never a reason to allocate up to kMaxData.
    struct stat st {};
    if (fstat(fileno(f_), &st) != 0 || int64_t(st.st_size) - pos_ - kHeader < int64_t(clen) + int64_t(dlen)) {
      stats_.truncated = true;
      stats_.truncated_at = pos_;
      return false;
    }
    ev.channel.resize(static_cast<size_t>(clen));
    ev.data.resize(static_cast<size_t>(dlen));
    if (std::fread(ev.channel.data(), 1, static_cast<size_t>(clen), f_) < static_cast<size_t>(clen) ||
        std::fread(ev.data.data(), 1, static_cast<size_t>(dlen), f_) < static_cast<size_t>(dlen)) {
      stats_.truncated = true;
      stats_.truncated_at = pos_;
      return false;
    }
    ev.event_number = be64s(h + 4);
    ev.timestamp_us = be64s(h + 12);
    ev.offset = pos_;
    pos_ += kHeader + clen + dlen;
    ++stats_.events;
    stats_.bytes = pos_;
    return true;
  }
}

bool LogReader::resync() {
  static constexpr size_t kBlock = 64 * 1024;
  std::vector<uint8_t> blk(kBlock);
  int64_t from = pos_ + 1;  // first candidate position
  for (;;) {
    size_t got = 0;
    if (fseeko(f_, static_cast<off_t>(from), SEEK_SET) == 0) got = std::fread(blk.data(), 1, kBlock, f_);
    for (size_t i = 0; i + 4 <= got; ++i) {
      if (blk[i] == 0xED && be32(&blk[i]) == kSync) {
        stats_.skipped_bytes += from + static_cast<int64_t>(i) - pos_;
        pos_ = from + static_cast<int64_t>(i);
        return true;
      }
    }
    if (got < kBlock) {  // the end: no sync word in the last bytes
      const int64_t stop = std::max(pos_ + 1, from + static_cast<int64_t>(got) - 3);
      stats_.skipped_bytes += stop - pos_;
      pos_ = stop;
      return false;
    }
    from += static_cast<int64_t>(got) - 3;  // a sync word may straddle two blocks
  }
}

std::string LogReader::damageReport() const {
  std::string s;
  if (stats_.resyncs) {
    s += std::to_string(stats_.skipped_bytes) + " corrupt bytes skipped in " + std::to_string(stats_.resyncs) +
         " place(s)";
  }
  if (stats_.truncated) {
    if (!s.empty()) s += "; ";
    s += "truncated: the event at byte " + std::to_string(stats_.truncated_at) + " is incomplete (read " +
         std::to_string(stats_.events) + " events up to there)";
  }
  return s;
}

LogWriter::LogWriter(const std::string& path, const Options& opt)
    : path_(path), cap_(std::max<size_t>(opt.buffer_bytes, 4096)) {
  int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (opt.exclusive ? O_EXCL : O_TRUNC);
  fd_ = ::open(path.c_str(), flags, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot create log '" + path + "': " + std::strerror(errno));
  buf_.reserve(cap_);
}

LogWriter::~LogWriter() { close(); }

void LogWriter::fail(const std::string& what, int err) {
  ++write_errors_;
  last_error_ = what + " '" + path_ + "': " + std::strerror(err);
}

bool LogWriter::append(int64_t timestamp_us, const std::string& channel, const void* data, size_t len, bool tagged) {
  const size_t n = kHeader + channel.size() + len;
  bool ok = true;
  if (!buf_.empty() && buf_.size() + n > cap_) ok = flush();
  uint8_t h[kHeader];
  putBe32(h, kSync);
  putBe64(h + 4, next_event_++);
  putBe64(h + 12, timestamp_us);
  putBe32(h + 20, static_cast<uint32_t>(channel.size()));
  putBe32(h + 24, static_cast<uint32_t>(len));
  buf_.insert(buf_.end(), h, h + kHeader);
  buf_.insert(buf_.end(), channel.begin(), channel.end());
  const auto* d = static_cast<const uint8_t*>(data);
  buf_.insert(buf_.end(), d, d + len);
  ends_.emplace_back(buf_.size(), tagged);
  if (buf_.size() >= cap_) ok = flush() && ok;
  return ok;
}

bool LogWriter::flush() {
  if (fd_ < 0 || buf_.empty()) return fd_ >= 0;
  size_t done = 0;
  int err = 0;
  while (done < buf_.size()) {
    const auto t0 = std::chrono::steady_clock::now();
    const ssize_t w = ::write(fd_, buf_.data() + done, buf_.size() - done);
    const auto us =
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count();
    max_call_us_ = std::max<int64_t>(max_call_us_, us);
    if (w < 0) {
      if (errno == EINTR) continue;
      err = errno;
      break;
    }
    if (w == 0) {
      err = ENOSPC;
      break;
    }
    done += static_cast<size_t>(w);
  }
  if (err == 0) {
    file_bytes_ += static_cast<int64_t>(buf_.size());
    buf_.clear();
    ends_.clear();
    return true;
  }
  // Keep the complete events that made it; cut the partial one off; count the rest as lost.
  size_t keep = 0, kept_events = 0;
  while (kept_events < ends_.size() && ends_[kept_events].first <= done) keep = ends_[kept_events++].first;
  for (size_t i = kept_events; i < ends_.size(); ++i) {
    ++lost_events_;
    if (ends_[i].second) ++lost_tagged_;
  }
  file_bytes_ += static_cast<int64_t>(keep);
  if (done > keep) {
    if (::ftruncate(fd_, static_cast<off_t>(file_bytes_)) != 0) fail("cannot cut back the partial event of", errno);
  }
  ::lseek(fd_, static_cast<off_t>(file_bytes_), SEEK_SET);
  fail("write to log", err);
  buf_.clear();
  ends_.clear();
  return false;
}

bool LogWriter::sync() {
  if (!flush()) return false;
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = ::fdatasync(fd_);
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count();
  max_call_us_ = std::max<int64_t>(max_call_us_, us);
  // Character devices (/dev/full, /dev/null) cannot sync: not an error of the log.
  if (rc != 0 && errno != EINVAL && errno != EROFS) {
    fail("cannot sync log", errno);
    return false;
  }
  return true;
}

void LogWriter::write(int64_t timestamp_us, const std::string& channel, const void* data, size_t len) {
  if (!append(timestamp_us, channel, data, len)) throw std::runtime_error(last_error_);
}

void LogWriter::close() {
  if (fd_ >= 0) {
    flush();
    ::close(fd_);
    fd_ = -1;
  }
}

}  // namespace mocart
