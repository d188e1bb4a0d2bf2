// mocart-record: an LCM recorder that cannot fall behind. A receive thread only drains the socket into memory;
// a writer thread writes the LCM log format, syncs at a bounded interval, splits files, and writes the
// recorder's own events (LOG_METADATA first in every file, RECORDER_STATUS periodically, RECORDER_SUMMARY last).
// Nothing is dropped silently: beyond the memory cap messages are counted as cap drops; messages that cannot be
// written (disk full) are counted as unwritten; the kernel's drops on the socket are read from /proc/net/udp.
#pragma once

#include "mocart/channels.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace mocart {
class LogWriter;
}

namespace mocart::recorder {

struct Options {
  std::string out;              ///< OUT.lcmlog (split files: OUT.00001.lcmlog, ...)
  std::string lcm_url;          ///< "" = $LCM_DEFAULT_URL, else LCM's default
  std::string channels = ".*";  ///< subscription regex
  double recv_buf_mb = 32;      ///< socket receive buffer asked for (recv_buf_size in the URL)
  bool recv_buf_given =
      false;                  ///< --recv-buf-mb given: it replaces a recv_buf_size in the URL (else it only raises it)
  double max_queue_mb = 256;  ///< memory cap of the queue between the threads
  double fsync_s = 1.0;       ///< flush + fdatasync interval
  double split_mb = 0;        ///< start a new file beyond this size (0: never)
  double split_s = 0;         ///< start a new file after this long (0: never)
  int priority = 20;          ///< SCHED_RR priority of the receive thread (0: normal scheduling)
  double status_s = channels::kRecorderStatusDefaultS;  ///< RECORDER_STATUS interval, s
  bool force = false;                                   ///< overwrite existing files
  bool chunks = true;         ///< events packed in log chunks (LOG_CHUNK, lcmtypes/README.md); false: a plain LCM log
  int first_index = 0;        ///< the first file's split index (a restarted recorder continues after its files)
  bool join_session = false;  ///< --session bus: `out` is a folder; record into out/<session_id>/session.lcmlog
  std::string command_line;   ///< for the metadata
  std::string config_path;    ///< session config given (its text goes into the metadata)
};

/// File `index` of a split recording: index 0 is `base` itself; then OUT.00001.lcmlog, OUT.00002.lcmlog, ...
/// (the index goes before the .lcmlog extension so the files stay logs to every tool; a base without that
/// extension gets the suffix appended: OUT.00001).
std::string splitFileName(const std::string& base, int index);

/// The first split index after every existing file of `base` (0 if none exists): where a recorder restarted in
/// the same session continues without overwriting anything.
int nextFreeIndex(const std::string& base);

/// The URL with recv_buf_size=bytes: with `override` it replaces any value, else it only raises a smaller one (or
/// adds it). Only for udpm:// URLs ("" means LCM's default udpm URL); other providers are returned unchanged.
std::string urlWithRecvBuf(const std::string& url, int64_t bytes, bool override);

/// Shell-quoted command line.
std::string quoteCommandLine(int argc, char** argv);

/// mocart-record's run: the URL from the config when --lcm-url is not given, record until a stop is requested,
/// then drain and summarise. The exit code of Recorder::stop() (0: nothing lost, 1: losses). Throws what
/// loadSessionConfig and Recorder::start throw.
int recordUntilStopped(Options o);

/// One message held between the receive and the writer thread.
struct QueuedMessage {
  int64_t recv_utime = 0;
  std::string channel;
  std::vector<uint8_t> data;
  /// Memory it is charged for: payload, channel name and a fixed bookkeeping overhead.
  int64_t cost() const { return static_cast<int64_t>(data.size() + channel.size()) + kOverhead; }
  static constexpr int64_t kOverhead = 96;
};

/// Per-channel arrival accounting.
struct ChannelCounts {
  int64_t received = 0;  ///< arrived (queued or dropped at the cap)
  int64_t cap_drops = 0;
  int64_t seq_gaps = -1;  ///< missing sequence numbers on arrival; -1 if the type carries none
  int64_t last_seq = -1;
  int64_t seq_back = 0;  ///< sequence numbers that went back (a publisher restarted) or repeated
};

/// The queue between the threads: bounded by memory, never blocking the producer. push() is all the receive
/// thread does per message; beyond the cap the message is dropped and counted (total and per channel).
class MessageQueue {
 public:
  explicit MessageQueue(int64_t cap_bytes) : cap_(cap_bytes) {}
  /// seq: the message's sequence number or -1 (see mocart/seq.hpp). False if dropped at the cap.
  bool push(QueuedMessage&& m, int64_t seq);
  /// Moves every queued message to the back of out after waiting up to `timeout` if there is none (push() does
  /// not wake the waiter: the writer polls; wake() does). Returns the count.
  size_t popAll(std::deque<QueuedMessage>& out, std::chrono::microseconds timeout);
  /// The writer has written (or given up on) this many popped messages: they stop counting against the cap.
  void release(int64_t messages, int64_t bytes);
  void wake();
  struct Stats {
    int64_t received = 0;          ///< pushed (queued or dropped)
    int64_t queued_messages = 0;   ///< queued or popped, not yet released
    int64_t queued_bytes = 0;      ///< their cost
    int64_t max_queued_bytes = 0;  ///< high-water mark
    int64_t cap_drops = 0;
  };
  Stats stats() const;
  std::map<std::string, ChannelCounts> channels() const;
  int64_t capBytes() const { return cap_; }

 private:
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<QueuedMessage> q_;
  bool woken_ = false;
  int64_t cap_;
  Stats st_;
  std::unordered_map<std::string, ChannelCounts> ch_;
};

/// The socket LCM receives on and what the kernel says about it.
struct SocketInfo {
  int fd = -1;
  unsigned long inode = 0;
  int64_t recv_buf_bytes = -1;  ///< granted receive buffer: getsockopt(SO_RCVBUF) / 2 (the kernel reports it doubled)
};
/// Finds the UDP socket behind an LCM file descriptor (or, if that is not a socket, the process's UDP socket
/// bound to `port`).
SocketInfo findSocket(int lcm_fd, int port);
/// Datagrams the kernel dropped on the socket with this inode (the "drops" column of /proc/self/net/udp), or -1.
int64_t kernelDrops(unsigned long inode);
/// net.core.rmem_max, or -1.
int64_t rmemMax();

/// The recorder: start() opens the first file and the bus and starts both threads; stop() drains, writes the
/// summary, syncs and closes. Throws std::runtime_error if it cannot start.
class Recorder {
 public:
  explicit Recorder(Options opt);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;
  void start();
  /// Returns the process exit code: 0 if every received message was written, 1 if any was lost
  /// (cap drops, unwritten, kernel drops).
  int stop();
  std::string summaryLine() const;

 private:
  void startBusAndThreads(std::unique_ptr<LogWriter>& first_file);
  void startPingAnswerer();
  struct Impl;
  Impl* impl_;
};

}  // namespace mocart::recorder
