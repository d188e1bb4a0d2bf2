// Log chunks: consecutive events of an LCM log packed losslessly into one event (mocart.log_chunk_t on LOG_CHUNK),
// as MCAP and ROS bags pack theirs. The body (lcmtypes/README.md, log chunks) holds a table of the events (channel,
// timestamp, event number, size) and then each channel's payloads: when they are all of one size, each byte column
// XORed with the one before it, so a field that does not change is a run of zeros; LZ4 then packs the body. The
// writer (LogWriter) and the reader (LogReader) use these; so does mocart-estimator for a chunk replayed onto the
// bus by stock lcm-logplayer.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace mocart {

inline constexpr const char* kLogChunkChannel = "LOG_CHUNK";

namespace chunk {

/// The largest body a reader unpacks (a writer's chunks are ~256 KiB at most): anything larger is damage.
constexpr size_t kMaxBodyBytes = 16u << 20;

/// One event of a chunk; channel and data point into the Unpacker until its next unpack().
struct Event {
  int64_t event_number = 0;
  int64_t timestamp_us = 0;
  std::string_view channel;
  const uint8_t* data = nullptr;
  size_t size = 0;
};

/// Collects events and packs them into one log_chunk_t message.
class Packer {
 public:
  void add(int64_t event_number, int64_t timestamp_us, std::string_view channel, const void* data, size_t len,
           bool tagged = false);
  size_t events() const { return items_.size(); }
  /// Of the events added: how many were tagged (LogWriter::append's tag).
  size_t tagged() const { return tagged_; }
  /// The events' bytes as a plain log would hold them (28-byte headers, channels, payloads).
  size_t plainBytes() const { return plain_bytes_; }
  int64_t firstTimestamp() const { return items_.empty() ? 0 : items_.front().timestamp_us; }
  int64_t firstEvent() const { return items_.empty() ? 0 : items_.front().event_number; }
  /// The LCM encoding of a log_chunk_t holding the events added (at least one), into out; then starts again.
  void pack(std::vector<uint8_t>& out);

 private:
  struct Item {
    int64_t event_number, timestamp_us;
    uint32_t channel;
    size_t offset, size;
  };
  uint32_t channelIndex(std::string_view channel);
  // Every buffer keeps its capacity from one chunk to the next: no allocation per chunk once warm.
  std::vector<std::string> channels_;  ///< the first nchannels_ are this chunk's
  size_t nchannels_ = 0;
  std::vector<Item> items_;
  std::vector<const Item*> of_;
  std::vector<const uint8_t*> rows_;
  std::vector<uint8_t> data_, body_, packed_, msg_data_, zeros_;
  size_t tagged_ = 0, plain_bytes_ = 0;
};

/// Unpacks log_chunk_t messages, keeping its buffers from one to the next.
class Unpacker {
 public:
  /// False, with why, if msg is not a log_chunk_t or its body is damaged (then none of its events is given:
  /// declaredEvents() says how many its header claims, 0 if even that is unreadable).
  bool unpack(const uint8_t* msg, size_t len, std::string& why);
  /// Only the events of the channels `want` takes are given (the others' payloads are checked for size, not
  /// unpacked); unset: all. Kept from one unpack() to the next.
  void setWanted(std::function<bool(std::string_view channel)> want) { want_ = std::move(want); }
  size_t size() const { return events_.size(); }
  /// Every event of the last chunk unpacked, wanted or not, and their bytes as a plain log holds them (28-byte
  /// headers, channels, payloads).
  size_t chunkEvents() const { return chunk_events_; }
  size_t chunkPlainBytes() const { return chunk_plain_bytes_; }
  const Event& operator[](size_t i) const { return events_[i]; }
  int64_t declaredEvents() const { return declared_; }

 private:
  bool parse(std::string& why);
  std::vector<uint8_t> body_, out_;
  std::vector<std::string> channels_;
  std::vector<Event> events_;
  std::vector<uint32_t> chan_;
  std::vector<size_t> off_, of_;
  std::vector<uint8_t*> rows_;
  std::vector<uint8_t> zeros_;
  std::vector<bool> wanted_;  ///< per channel of the chunk
  std::function<bool(std::string_view)> want_;
  int64_t declared_ = 0;
  size_t chunk_events_ = 0, chunk_plain_bytes_ = 0;
};

/// True if the message starts with log_chunk_t's fingerprint (what a reader checks before unpacking).
bool isChunk(const uint8_t* msg, size_t len);

}  // namespace chunk
}  // namespace mocart
