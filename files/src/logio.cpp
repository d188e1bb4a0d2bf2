#include "mocart/logio.hpp"

#include "mocart/core/bytes.hpp"
#include "mocart/errors.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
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

namespace {
constexpr size_t kReadBuffer = 1 << 20;  // one pread per MiB: a few syscalls per thousand events
constexpr size_t kMinReadBuffer = 4096;
}  // namespace

LogReader::LogReader(const std::string& path, const Options& opt)
    : path_(path), unpack_chunks_(opt.unpack_chunks), channels_(opt.channels) {
  chunk_.setWanted(channels_);
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw InputError("cannot open log '" + path + "': " + std::strerror(errno));
}

LogReader::~LogReader() {
  if (fd_ >= 0) ::close(fd_);
}

int64_t LogReader::fileSize() const {
  struct stat st {};
  return fstat(fd_, &st) == 0 ? static_cast<int64_t>(st.st_size) : -1;
}

size_t LogReader::fill(size_t n) {
  const int64_t end = buf_start_ + static_cast<int64_t>(buf_len_);
  if (pos_ >= buf_start_ && pos_ + static_cast<int64_t>(n) <= end) return n;
  // Keep the bytes from pos_ on (the start of the event being read), drop the rest.
  if (pos_ >= buf_start_ && pos_ < end) {
    const size_t off = static_cast<size_t>(pos_ - buf_start_);
    std::memmove(buf_.data(), buf_.data() + off, buf_len_ - off);
    buf_len_ -= off;
  } else {
    buf_len_ = 0;
  }
  buf_start_ = pos_;
  if (buf_.size() < std::max(n, kReadBuffer)) {
    // Never more than the file holds (a corrupt length must not allocate, nor a small log a whole MiB).
    const int64_t size = fileSize();
    const int64_t left = std::max<int64_t>(size - pos_, 0);
    if (static_cast<int64_t>(n) > left) n = static_cast<size_t>(left);
    const size_t want = std::max({n, kMinReadBuffer, std::min<size_t>(kReadBuffer, static_cast<size_t>(left))});
    if (buf_.size() < want) buf_.resize(want);
  }
  while (buf_len_ < n) {
    const ssize_t r = ::pread(fd_, buf_.data() + buf_len_, buf_.size() - buf_len_,
                              static_cast<off_t>(buf_start_ + static_cast<int64_t>(buf_len_)));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    buf_len_ += static_cast<size_t>(r);
  }
  return std::min(n, buf_len_);
}

bool LogReader::next(LogEvent& ev) {
  LogEventView v;
  if (!next(v)) return false;
  ev.channel.assign(v.channel);
  ev.data.assign(v.data, v.data + v.size);
  ev.event_number = v.event_number;
  ev.timestamp_us = v.timestamp_us;
  ev.offset = v.offset;
  return true;
}

bool LogReader::next(LogEventView& ev) {
  for (;;) {
    if (chunk_next_ < chunk_.size()) {
      const chunk::Event& e = chunk_[chunk_next_++];
      ev.channel = e.channel;
      ev.data = e.data;
      ev.size = e.size;
      ev.event_number = e.event_number;
      ev.timestamp_us = e.timestamp_us;
      ev.offset = chunk_offset_;
      ++stats_.events;
      return true;
    }
    if (!nextInFile(ev)) return false;
    if (!unpack_chunks_ || ev.channel != kLogChunkChannel) {
      if (channels_ && !channels_(ev.channel)) continue;
      ++stats_.events;
      return true;
    }
    std::string why;
    chunk_next_ = 0;
    chunk_offset_ = ev.offset;
    if (!chunk_.unpack(ev.data, ev.size, why)) {
      if (!stats_.bad_chunks++) {
        stats_.first_bad_chunk_at = ev.offset;
        stats_.first_bad_chunk_why = why;
      }
      stats_.bad_chunk_events += chunk_.declaredEvents();
      continue;
    }
    ++stats_.chunks;
    stats_.chunked_events += static_cast<int64_t>(chunk_.chunkEvents());
    stats_.chunk_file_bytes += kHeader + static_cast<int64_t>(ev.channel.size() + ev.size);
    stats_.chunk_plain_bytes += static_cast<int64_t>(chunk_.chunkPlainBytes());
  }
}

bool LogReader::nextInFile(LogEventView& ev) {
  for (;;) {
    const size_t got = fill(kHeader);
    if (got == 0) return false;  // clean end
    if (got < kHeader) {
      stats_.truncated = true;
      stats_.truncated_at = pos_;
      return false;
    }
    const uint8_t* h = buf_.data() + (pos_ - buf_start_);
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
    // fill() allocates only what the file holds: a length beyond the end is a truncated tail (or a corrupt header
    // that happens to pass the checks above), never a reason to allocate up to kMaxData.
    const size_t n = kHeader + static_cast<size_t>(clen) + static_cast<size_t>(dlen);
    if (fill(n) < n) {
      stats_.truncated = true;
      stats_.truncated_at = pos_;
      return false;
    }
    h = buf_.data() + (pos_ - buf_start_);
    ev.channel = std::string_view(reinterpret_cast<const char*>(h + kHeader), static_cast<size_t>(clen));
    ev.data = h + kHeader + clen;
    ev.size = static_cast<size_t>(dlen);
    ev.event_number = be64s(h + 4);
    ev.timestamp_us = be64s(h + 12);
    ev.offset = pos_;
    pos_ += static_cast<int64_t>(n);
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
    while (got < kBlock) {
      const ssize_t r =
          ::pread(fd_, blk.data() + got, kBlock - got, static_cast<off_t>(from + static_cast<int64_t>(got)));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) break;
      got += static_cast<size_t>(r);
    }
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
  if (stats_.bad_chunks) {
    if (!s.empty()) s += "; ";
    s += std::to_string(stats_.bad_chunks) + " damaged log chunk(s) skipped, " +
         std::to_string(stats_.bad_chunk_events) + " events lost, as their headers say (the first at byte " +
         std::to_string(stats_.first_bad_chunk_at) + ": " + stats_.first_bad_chunk_why + ")";
  }
  return s;
}

LogWriter::LogWriter(const std::string& path, const Options& opt)
    : path_(path),
      cap_(std::max<size_t>(opt.buffer_bytes, 4096)),
      chunks_(opt.chunks),
      chunk_bytes_(std::min(opt.chunk_bytes, chunk::kMaxBodyBytes / 2)),
      chunk_span_us_(opt.chunk_span_us) {
  int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (opt.exclusive ? O_EXCL : O_TRUNC);
  fd_ = ::open(path.c_str(), flags, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot create log '" + path + "': " + std::strerror(errno));
  buf_.reserve(cap_);
  ends_.reserve(cap_ / 64);  // a buffer of chunks holds few events, of plain events many: grown (rarely) beyond
  if (opt.background) {
    out_.reserve(cap_);
    out_ends_.reserve(cap_ / 64);
    thread_ = std::thread([this] { backgroundLoop(); });
  }
}

LogWriter::~LogWriter() { close(); }

void LogWriter::backgroundLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    cv_.wait(lock, [&] { return in_flight_ || stopping_; });
    if (!in_flight_) return;  // stopping, nothing in flight
    lock.unlock();
    bool ok;
    if (out_nheld_) {
      assemble();
      ok = writeOut(assembled_, assembled_ends_);
    } else {
      ok = writeOut(out_, out_ends_);
    }
    lock.lock();
    out_ok_ = out_ok_ && ok;
    in_flight_ = false;
    cv_.notify_all();
  }
}

void LogWriter::settle() const {
  if (!thread_.joinable()) return;
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return !in_flight_; });
}

bool LogWriter::collect() {
  if (!thread_.joinable()) return true;
  settle();
  std::lock_guard<std::mutex> lock(mu_);
  const bool ok = out_ok_;
  out_ok_ = true;
  return ok;
}

void LogWriter::fail(const std::string& what, int err) {
  ++write_errors_;
  last_error_ = what + " '" + path_ + "': " + std::strerror(err);
}

bool LogWriter::append(int64_t timestamp_us, std::string_view channel, const void* data, size_t len, bool tagged) {
  // An event larger than a chunk goes as it is (a chunk's body is bounded: chunk::kMaxBodyBytes).
  const bool plain = !chunks_ || channel == kLogChunkChannel || channel == "LOG_METADATA" || channel == "LOG_SOURCE" ||
                     kHeader + channel.size() + len > chunk_bytes_;
  if (plain) {
    bool ok = closeChunk();
    const int64_t number = next_event_++;
    return buffer(number, timestamp_us, channel, data, len, End{0, 1, tagged ? 1u : 0u}) && ok;
  }
  bool ok = true;
  const bool far = packer_.events() && std::abs(timestamp_us - packer_.firstTimestamp()) >= chunk_span_us_;
  if (far || packer_.plainBytes() + kHeader + channel.size() + len > chunk_bytes_) ok = closeChunk();
  packer_.add(next_event_++, timestamp_us, channel, data, len, tagged);
  return ok;
}

namespace {
void appendEvent(std::vector<uint8_t>& b, int64_t number, int64_t timestamp_us, std::string_view channel,
                 const void* data, size_t len) {
  uint8_t h[kHeader];
  putBe32(h, kSync);
  putBe64(h + 4, number);
  putBe64(h + 12, timestamp_us);
  putBe32(h + 20, static_cast<uint32_t>(channel.size()));
  putBe32(h + 24, static_cast<uint32_t>(len));
  b.insert(b.end(), h, h + kHeader);
  b.insert(b.end(), channel.begin(), channel.end());
  const auto* d = static_cast<const uint8_t*>(data);
  b.insert(b.end(), d, d + len);
}
}  // namespace

bool LogWriter::closeChunk() {
  if (!packer_.events()) return true;
  End e{0, static_cast<uint32_t>(packer_.events()), static_cast<uint32_t>(packer_.tagged())};
  if (!thread_.joinable()) {
    const int64_t number = packer_.firstEvent(), t = packer_.firstTimestamp();
    packer_.pack(packed_);
    return buffer(number, t, kLogChunkChannel, packed_.data(), packed_.size(), e);
  }
  // Background: held in its place, packed by the writer's thread; packer_ takes an emptied one back.
  if (nheld_ == held_.size()) held_.emplace_back();
  std::swap(packer_, held_[nheld_]);
  held_bytes_ += held_[nheld_].plainBytes();
  e.end = buf_.size();
  e.held = static_cast<int32_t>(nheld_++);
  ends_.push_back(e);
  return buf_.size() + held_bytes_ >= cap_ ? flushBuffer() : true;
}

void LogWriter::assemble() {
  assembled_.clear();
  assembled_ends_.clear();
  size_t from = 0;
  for (End e : out_ends_) {
    if (e.held < 0) {
      assembled_.insert(assembled_.end(), out_.begin() + static_cast<std::ptrdiff_t>(from),
                        out_.begin() + static_cast<std::ptrdiff_t>(e.end));
      from = e.end;
    } else {
      chunk::Packer& p = out_held_[static_cast<size_t>(e.held)];
      const int64_t number = p.firstEvent(), t = p.firstTimestamp();
      p.pack(bg_packed_);
      appendEvent(assembled_, number, t, kLogChunkChannel, bg_packed_.data(), bg_packed_.size());
      e.held = -1;
    }
    e.end = assembled_.size();
    assembled_ends_.push_back(e);
  }
  out_.clear();
  out_ends_.clear();
  out_nheld_ = 0;
}

bool LogWriter::buffer(int64_t number, int64_t timestamp_us, std::string_view channel, const void* data, size_t len,
                       End e) {
  const size_t n = kHeader + channel.size() + len;
  bool ok = true;
  if ((!buf_.empty() || nheld_) && buf_.size() + held_bytes_ + n > cap_) ok = flushBuffer();
  appendEvent(buf_, number, timestamp_us, channel, data, len);
  e.end = buf_.size();
  ends_.push_back(e);
  if (buf_.size() + held_bytes_ >= cap_) ok = flushBuffer() && ok;
  return ok;
}

bool LogWriter::flush() {
  const bool ok = closeChunk();
  return flushBuffer() && ok;
}

bool LogWriter::flushBuffer() {
  if (!thread_.joinable()) return fd_ >= 0 && (buf_.empty() || writeOut(buf_, ends_));
  // Background: the previous buffer's result, then this one handed over (the emptied one comes back to fill).
  const bool ok = collect();
  if (fd_ < 0) return false;
  if (buf_.empty() && !nheld_) return ok;
  {
    std::lock_guard<std::mutex> lock(mu_);
    std::swap(buf_, out_);
    std::swap(ends_, out_ends_);
    std::swap(held_, out_held_);  // the packers the thread emptied come back
    out_nheld_ = nheld_;
    nheld_ = held_bytes_ = 0;
    in_flight_ = true;
  }
  cv_.notify_all();
  return ok;
}

bool LogWriter::writeOut(std::vector<uint8_t>& b, std::vector<End>& ends) {
  size_t done = 0;
  int err = 0;
  while (done < b.size()) {
    const auto t0 = std::chrono::steady_clock::now();
    const ssize_t w = ::write(fd_, b.data() + done, b.size() - done);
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
    file_bytes_ += static_cast<int64_t>(b.size());
    b.clear();
    ends.clear();
    return true;
  }
  // Keep the complete events that made it; cut the partial one off; count the rest as lost.
  size_t keep = 0, kept_events = 0;
  while (kept_events < ends.size() && ends[kept_events].end <= done) keep = ends[kept_events++].end;
  for (size_t i = kept_events; i < ends.size(); ++i) {
    lost_events_ += ends[i].events;
    lost_tagged_ += ends[i].tagged;
  }
  file_bytes_ += static_cast<int64_t>(keep);
  if (done > keep) {
    if (::ftruncate(fd_, static_cast<off_t>(file_bytes_)) != 0) fail("cannot cut back the partial event of", errno);
  }
  ::lseek(fd_, static_cast<off_t>(file_bytes_), SEEK_SET);
  fail("write to log", err);
  b.clear();
  ends.clear();
  return false;
}

bool LogWriter::sync() {
  if (!flush() || !collect()) return false;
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

void LogWriter::write(int64_t timestamp_us, std::string_view channel, const void* data, size_t len) {
  if (!append(timestamp_us, channel, data, len)) throw std::runtime_error(lastError());  // after the write in flight
}

bool LogWriter::close() {
  if (fd_ < 0) return true;
  bool ok = flush();
  ok = collect() && ok;
  if (thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stopping_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  if (::close(fd_) != 0 && errno != EINTR) {
    fail("cannot close log", errno);
    ok = false;
  }
  fd_ = -1;
  return ok;
}

}  // namespace mocart
