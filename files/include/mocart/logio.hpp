// Reading and writing LCM event logs (the format lcm-logger writes and lcm-logplayer reads), with damage reporting:
// a bad sync word is skipped to the next good event and counted; a truncated tail stops the read and says where.
#pragma once

#include "mocart/log_chunk.hpp"

#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace mocart {

struct LogEvent {
  int64_t event_number = 0;
  int64_t timestamp_us = 0;  ///< receive time written by the logger
  std::string channel;
  std::vector<uint8_t> data;
  int64_t offset = 0;  ///< byte offset of the event header in the file
};

/// One event as the reader's buffer holds it: channel and data point into the reader and stay valid until its next
/// call (no copy: what a tool that only passes bytes on uses).
struct LogEventView {
  int64_t event_number = 0;
  int64_t timestamp_us = 0;
  std::string_view channel;
  const uint8_t* data = nullptr;
  size_t size = 0;
  int64_t offset = 0;
};

struct LogReadStats {
  int64_t events = 0;               ///< events given (a chunk's each)
  int64_t bytes = 0;                ///< bytes of the file read
  int64_t resyncs = 0;              ///< times a bad header was skipped
  int64_t skipped_bytes = 0;        ///< bytes skipped while resynchronising
  bool truncated = false;           ///< the file ended inside an event
  int64_t truncated_at = -1;        ///< offset of the damaged event
  int64_t chunks = 0;               ///< log chunks unpacked (LOG_CHUNK events)
  int64_t chunked_events = 0;       ///< the events they held
  int64_t chunk_file_bytes = 0;     ///< their bytes in the file, event headers included
  int64_t chunk_plain_bytes = 0;    ///< their events' bytes as a plain log would hold them
  int64_t bad_chunks = 0;           ///< chunks that did not unpack: skipped, their events lost
  int64_t bad_chunk_events = 0;     ///< the events those said they held
  int64_t first_bad_chunk_at = -1;  ///< byte offset of the first
  std::string first_bad_chunk_why;  ///< and what was wrong with it
};

/// Reads through its own buffer (pread of up to 1 MiB at a time, no per-event system call or allocation: ev's
/// channel and data keep their capacity from one event to the next). A file that grows while it is read (a live
/// log) is read on: the end is looked for again at every next(). A log chunk (LOG_CHUNK, log_chunk.hpp) is given as
/// the events it holds, each with the chunk's offset; one that does not unpack is counted and skipped.
class LogReader {
 public:
  struct Options {
    bool unpack_chunks = true;  ///< false: a chunk is given as the LOG_CHUNK event it is in the file
    /// When set, only the events of the channels it takes are given (stats().events counts those): a chunk's other
    /// payloads are not unpacked (a pass that wants the mocap frames only: mocart-offline's smoothed markers).
    std::function<bool(std::string_view channel)> channels;
  };
  /// Throws mocart::InputError (process.hpp: exit code 3) if the file cannot be opened.
  explicit LogReader(const std::string& path) : LogReader(path, Options{}) {}
  LogReader(const std::string& path, const Options& opt);
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;
  /// Next good event; false at the end of the file or at a truncated tail (see stats()).
  bool next(LogEvent& ev);
  /// The same without copying the event out of the reader's buffer.
  bool next(LogEventView& ev);
  const LogReadStats& stats() const { return stats_; }
  const std::string& path() const { return path_; }
  /// Byte offset of the next event to read (the bytes consumed so far, skipped ones included): for progress.
  int64_t position() const { return pos_; }
  /// The file's size in bytes now (-1 if it cannot be stat'ed): with position(), how far the read has got.
  int64_t fileSize() const;
  /// A one-line summary of any damage ("" if none).
  std::string damageReport() const;

 private:
  /// The next event in the file, a chunk as it is.
  bool nextInFile(LogEventView& ev);
  /// After a bad header at pos_: moves pos_ to the next sync word (true) or the end (false), counting skipped bytes.
  bool resync();
  /// Makes the file's bytes [pos_, pos_ + n) available at buf_[pos_ - buf_start_]; returns how many are there (< n
  /// only at the end of the file). Grows the buffer beyond its usual size only for what the file holds.
  size_t fill(size_t n);

  std::string path_;
  int fd_ = -1;
  int64_t pos_ = 0;
  std::vector<uint8_t> buf_;  ///< the file's bytes [buf_start_, buf_start_ + buf_len_)
  int64_t buf_start_ = 0;
  size_t buf_len_ = 0;
  LogReadStats stats_;
  bool unpack_chunks_ = true;
  std::function<bool(std::string_view)> channels_;  ///< Options::channels
  chunk::Unpacker chunk_;  ///< the chunk being given, its next event chunk_next_, its offset in the file
  size_t chunk_next_ = 0;
  int64_t chunk_offset_ = 0;
};

/// Writes the LCM log format through its own buffer, in whole events. write() throws on a failed write (tools
/// that must not produce a damaged log); append()/flush()/sync() never throw and are what the recorder uses: a
/// failed or short write is cut back (ftruncate) to the last complete event, the events that could not be written
/// are counted, and later writes carry on (event numbers then skip the lost ones), so the file is always a clean
/// log up to its end.
class LogWriter {
 public:
  struct Options {
    size_t buffer_bytes = 1 << 20;  ///< flushed when full (and by flush()/sync())
    bool exclusive = false;         ///< fail if the file exists (O_EXCL)
    /// A full buffer is written out by a thread of the writer's own while the caller fills a second one, so the
    /// write(2)s (mostly the kernel's page-cache copy) overlap the caller's work: mocart-offline. A failed background
    /// write is returned by the next flush(), sync() or close(); the counters and lastError() wait for the write in
    /// flight. Off: every flush is written by the caller (the recorder, which times its writes).
    bool background = false;
    /// Events are packed into log chunks (log_chunk.hpp), closed at chunk_bytes of plain events, at chunk_span_us
    /// of log time from their first, by flush(), sync() and close(), and before an event that is never packed:
    /// of LOG_METADATA or LOG_SOURCE (which readers look for first in a file) or LOG_CHUNK, or larger than
    /// chunk_bytes (at most 8 MiB).
    bool chunks = true;
    size_t chunk_bytes = 256 * 1024;
    int64_t chunk_span_us = 1000000;
  };
  /// Throws std::runtime_error if the file cannot be created.
  explicit LogWriter(const std::string& path) : LogWriter(path, Options{}) {}
  LogWriter(const std::string& path, const Options& opt);
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;
  void write(int64_t timestamp_us, std::string_view channel, const void* data, size_t len);
  void write(int64_t timestamp_us, std::string_view channel, const std::vector<uint8_t>& data) {
    write(timestamp_us, channel, data.data(), data.size());
  }
  /// Buffers one event (flushing first if it does not fit). tagged events are counted apart in lostTagged()
  /// (the recorder tags bus messages). False if a flush failed (see lastError()).
  bool append(int64_t timestamp_us, std::string_view channel, const void* data, size_t len, bool tagged = false);
  /// Writes the buffer out. False on a failed or short write: the file is cut back to its last complete event
  /// and the events not written are counted as lost.
  bool flush();
  /// flush() then fdatasync(). False if either failed.
  bool sync();
  /// flush(), then closes the file. False if its write failed, or a background write that no flush() returned yet.
  bool close();
  int64_t events() const { return next_event_; }
  /// Bytes in the file (complete events written out) plus bytes buffered (an open chunk's as plain events).
  int64_t bytes() const {
    return settled().file_bytes_ + static_cast<int64_t>(buf_.size() + held_bytes_ + packer_.plainBytes());
  }
  int64_t fileBytes() const { return settled().file_bytes_; }
  int64_t lostEvents() const { return settled().lost_events_; }
  int64_t lostTagged() const { return settled().lost_tagged_; }
  int64_t writeErrors() const { return settled().write_errors_; }
  /// Longest single write(2) or fdatasync(2), us.
  int64_t maxCallUs() const { return settled().max_call_us_; }
  const std::string& lastError() const { return settled().last_error_; }
  const std::string& path() const { return path_; }

 private:
  /// Where a buffered event (a chunk, or one plain event) ends in the buffer, and the events and tagged ones it holds;
  /// held >= 0: a chunk closed but not packed yet (background writing), held_[held], at that place in the buffer.
  struct End {
    size_t end;
    uint32_t events, tagged;
    int32_t held = -1;
  };
  void fail(const std::string& what, int err);
  /// One event into the buffer, numbered number (flushing first if it does not fit).
  bool buffer(int64_t number, int64_t timestamp_us, std::string_view channel, const void* data, size_t len, End e);
  /// The open chunk packed and buffered (true at once without one).
  bool closeChunk();
  /// The buffer written out (or handed to the background thread), the open chunk left open.
  bool flushBuffer();
  /// Background: the buffer in flight with its held chunks packed in their places, into assembled_.
  void assemble();
  /// Writes out b (whose events end at ends); cuts a partial event off and counts the rest as lost on a failure.
  /// Clears both. The caller's thread, or the background thread while a write is in flight.
  bool writeOut(std::vector<uint8_t>& b, std::vector<End>& ends);
  /// Background: waits for the write in flight (at once without one).
  void settle() const;
  /// settle(), then the result of the background writes since the last collect() (true in the caller's mode).
  bool collect();
  const LogWriter& settled() const {
    settle();
    return *this;
  }
  void backgroundLoop();
  std::string path_;
  int fd_ = -1;
  size_t cap_;
  std::vector<uint8_t> buf_;
  std::vector<End> ends_;  ///< each buffered event's
  bool chunks_;
  size_t chunk_bytes_;
  int64_t chunk_span_us_;
  chunk::Packer packer_;  ///< the open chunk
  std::vector<uint8_t> packed_;
  // Background writing packs the chunks on the writer's thread too: a closed chunk is held (held_[0, nheld_), its
  // events' plain bytes held_bytes_) in its place in the buffer, and packed when the buffer is written out.
  std::vector<chunk::Packer> held_, out_held_;
  size_t nheld_ = 0, out_nheld_ = 0, held_bytes_ = 0;
  std::vector<uint8_t> assembled_, bg_packed_;
  std::vector<End> assembled_ends_;
  int64_t next_event_ = 0, file_bytes_ = 0, lost_events_ = 0, lost_tagged_ = 0, write_errors_ = 0, max_call_us_ = 0;
  std::string last_error_;
  // Background writing (Options::background): the buffer in flight, and the thread that writes it. While in_flight_
  // the thread owns out_, out_ends_, fd_'s file position and the counters above; the caller owns buf_ and ends_.
  std::vector<uint8_t> out_;
  std::vector<End> out_ends_;
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  bool in_flight_ = false, stopping_ = false;
  bool out_ok_ = true;  ///< false once a background write failed, until collect() returns it
  std::thread thread_;
};

}  // namespace mocart
