// Reading and writing LCM event logs (the format lcm-logger writes and lcm-logplayer reads), with damage reporting:
// a bad sync word is skipped to the next good event and counted; a truncated tail stops the read and says where.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace mocart {

struct LogEvent {
  int64_t event_number = 0;
  int64_t timestamp_us = 0;   ///< receive time written by the logger
  std::string channel;
  std::vector<uint8_t> data;
  int64_t offset = 0;         ///< byte offset of the event header in the file
};

struct LogReadStats {
  int64_t events = 0;
  int64_t bytes = 0;
  int64_t resyncs = 0;         ///< times a bad header was skipped
  int64_t skipped_bytes = 0;   ///< bytes skipped while resynchronising
  bool truncated = false;      ///< the file ended inside an event
  int64_t truncated_at = -1;   ///< offset of the damaged event
};

class LogReader {
 public:
  /// Throws std::runtime_error if the file cannot be opened.
  explicit LogReader(const std::string& path);
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;
  /// Next good event; false at the end of the file or at a truncated tail (see stats()).
  bool next(LogEvent& ev);
  const LogReadStats& stats() const { return stats_; }
  const std::string& path() const { return path_; }
  /// A one-line summary of any damage ("" if none).
  std::string damageReport() const;

 private:
  /// After a bad header at pos_: moves pos_ to the next sync word (true) or the end (false), counting skipped bytes.
  bool resync();

  std::string path_;
  FILE* f_ = nullptr;
  int64_t pos_ = 0;
  LogReadStats stats_;
};

class LogWriter {
 public:
  /// Throws std::runtime_error if the file cannot be created.
  explicit LogWriter(const std::string& path);
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;
  void write(int64_t timestamp_us, const std::string& channel, const void* data, size_t len);
  void write(int64_t timestamp_us, const std::string& channel, const std::vector<uint8_t>& data) {
    write(timestamp_us, channel, data.data(), data.size());
  }
  void close();
  int64_t events() const { return next_event_; }

 private:
  std::string path_;
  FILE* f_ = nullptr;
  int64_t next_event_ = 0;
};

}  // namespace mocart
