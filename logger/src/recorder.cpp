#include "mocart/recorder.hpp"

#include "mocart/session.hpp"

#include "mocart/bus_filter.hpp"
#include "mocart/channels.hpp"
#include "mocart/clock_ping.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/log_chunk.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/seq.hpp"
#include "mocart/udpm_receiver.hpp"

#include <lcm/lcm_version.h>
#include <spdlog/spdlog.h>
#include <lcm/lcm-cpp.hpp>
#include <mocart/log_metadata_t.hpp>
#include <mocart/recorder_status_t.hpp>
#include <nlohmann/json.hpp>

#include <dirent.h>
#include <netinet/in.h>
#include <pthread.h>
#include <pwd.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <unordered_map>

#ifndef MOCART_SOURCE_DIR
#define MOCART_SOURCE_DIR ""
#endif
#ifndef MOCART_BUILD_REVISION
#define MOCART_BUILD_REVISION "unknown"
#endif

namespace mocart::recorder {

// ---------------------------------------------------------------------------------------------------- helpers

std::string splitFileName(const std::string& base, int index) {
  if (index <= 0) return base;
  char num[16];
  std::snprintf(num, sizeof(num), "%05d", index);
  const std::string ext = ".lcmlog";
  const size_t slash = base.find_last_of('/');
  const size_t name_start = slash == std::string::npos ? 0 : slash + 1;
  if (base.size() - name_start > ext.size() && base.compare(base.size() - ext.size(), ext.size(), ext) == 0) {
    return base.substr(0, base.size() - ext.size()) + "." + num + ext;
  }
  return base + "." + num;
}

std::string urlWithRecvBuf(const std::string& url_in, int64_t bytes, bool override) {
  std::string url = url_in.empty() ? "udpm://239.255.76.67:7667" : url_in;
  if (url.rfind("udpm://", 0) != 0) return url_in;
  const std::string key = "recv_buf_size=";
  const size_t q = url.find('?');
  const std::string value = key + std::to_string(bytes);
  if (q == std::string::npos) return url + "?" + value;
  size_t p = url.find(key, q);
  while (p != std::string::npos && url[p - 1] != '?' && url[p - 1] != '&') p = url.find(key, p + 1);
  if (p == std::string::npos) return url + "&" + value;
  if (!override && std::atoll(url.c_str() + p + key.size()) >= bytes) return url;
  const size_t end = url.find('&', p);
  return url.substr(0, p) + value + (end == std::string::npos ? "" : url.substr(end));
}

std::string quoteCommandLine(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (i) s += ' ';
    const bool plain = !a.empty() && a.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789-_./=:,+@%") == std::string::npos;
    if (plain) {
      s += a;
    } else {
      s += '\'';
      for (char c : a) s += c == '\'' ? std::string("'\\''") : std::string(1, c);
      s += '\'';
    }
  }
  return s;
}

// ------------------------------------------------------------------------------------------------------ queue

bool MessageQueue::push(QueuedMessage&& m, int64_t seq) {
  const int64_t cost = m.cost();
  bool queued = false;
  {
    std::lock_guard<std::mutex> lk(mu_);
    ++st_.received;
    ChannelCounts& c = ch_[m.channel];
    ++c.received;
    if (seq >= 0) {
      if (c.seq_gaps < 0) c.seq_gaps = 0;
      if (c.last_seq >= 0 && seq > c.last_seq + 1) c.seq_gaps += seq - c.last_seq - 1;
      if (c.last_seq >= 0 && seq <= c.last_seq) ++c.seq_back;
      c.last_seq = seq;
    }
    if (st_.queued_bytes + cost > cap_) {
      ++st_.cap_drops;
      ++c.cap_drops;
    } else {
      st_.queued_bytes += cost;
      ++st_.queued_messages;
      st_.max_queued_bytes = std::max(st_.max_queued_bytes, st_.queued_bytes);
      q_.push_back(std::move(m));
      queued = true;
    }
  }
  // No wake-up per message: the writer takes what accumulated every few milliseconds (kWriterPollUs), so the
  // receive thread makes no futex call and the writer no context switch per message.
  return queued;
}

size_t MessageQueue::popAll(std::deque<QueuedMessage>& out, std::chrono::microseconds timeout) {
  std::unique_lock<std::mutex> lk(mu_);
  if (q_.empty() && timeout.count() > 0) cv_.wait_for(lk, timeout, [&] { return woken_; });
  woken_ = false;
  const size_t n = q_.size();
  if (out.empty()) {
    out.swap(q_);
  } else {
    for (auto& m : q_) out.push_back(std::move(m));
    q_.clear();
  }
  return n;
}

void MessageQueue::release(int64_t messages, int64_t bytes) {
  std::lock_guard<std::mutex> lk(mu_);
  st_.queued_messages -= messages;
  st_.queued_bytes -= bytes;
}

void MessageQueue::wake() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    woken_ = true;
  }
  cv_.notify_all();
}

MessageQueue::Stats MessageQueue::stats() const {
  std::lock_guard<std::mutex> lk(mu_);
  return st_;
}

std::map<std::string, ChannelCounts> MessageQueue::channels() const {
  std::lock_guard<std::mutex> lk(mu_);
  return std::map<std::string, ChannelCounts>(ch_.begin(), ch_.end());
}

// ----------------------------------------------------------------------------------------------------- socket

namespace {
bool isDgramSocket(int fd) {
  int type = 0;
  socklen_t len = sizeof(type);
  return fd >= 0 && getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) == 0 && type == SOCK_DGRAM;
}
int boundPort(int fd) {
  sockaddr_storage sa{};
  socklen_t len = sizeof(sa);
  if (getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len) != 0) return -1;
  if (sa.ss_family == AF_INET) return ntohs(reinterpret_cast<sockaddr_in*>(&sa)->sin_port);
  return -1;
}
}  // namespace

SocketInfo findSocket(int lcm_fd, int port) {
  SocketInfo s;
  int fd = isDgramSocket(lcm_fd) ? lcm_fd : -1;
  if (fd < 0) {
    // Not the socket itself (a notification pipe on some providers): look for our UDP socket on the port.
    if (DIR* d = opendir("/proc/self/fd")) {
      while (dirent* e = readdir(d)) {
        const int f = std::atoi(e->d_name);
        if (f > 2 && isDgramSocket(f) && boundPort(f) == port) {
          fd = f;
          break;
        }
      }
      closedir(d);
    }
  }
  if (fd < 0) return s;
  s.fd = fd;
  struct stat st {};
  if (fstat(fd, &st) == 0) s.inode = static_cast<unsigned long>(st.st_ino);
  int buf = 0;
  socklen_t len = sizeof(buf);
  // The kernel reports twice what was granted (the doubling covers its bookkeeping): keep the granted size.
  if (getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &buf, &len) == 0) s.recv_buf_bytes = buf / 2;
  return s;
}

int64_t kernelDrops(unsigned long inode) {
  if (inode == 0) return -1;
  for (const char* path : {"/proc/self/net/udp", "/proc/self/net/udp6"}) {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::vector<std::string> f;
      std::string t;
      while (ls >> t) f.push_back(t);
      // sl local rem st tx:rx tr:tm retrnsmt uid timeout inode ref pointer drops
      if (f.size() >= 13 && std::strtoul(f[9].c_str(), nullptr, 10) == inode) {
        return std::strtoll(f[12].c_str(), nullptr, 10);
      }
    }
  }
  return -1;
}

int64_t rmemMax() {
  std::ifstream in("/proc/sys/net/core/rmem_max");
  int64_t v = -1;
  if (in >> v) return v;
  return -1;
}

// --------------------------------------------------------------------------------------------------- recorder

namespace {
std::string runCommand(const std::string& cmd) {
  std::string out;
  if (FILE* p = popen(cmd.c_str(), "r")) {
    char b[256];
    while (std::fgets(b, sizeof(b), p)) out += b;
    pclose(p);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}
std::set<pid_t> threadIds() {
  std::set<pid_t> ids;
  if (DIR* d = opendir("/proc/self/task")) {
    while (dirent* e = readdir(d)) {
      if (e->d_name[0] != '.') ids.insert(static_cast<pid_t>(std::atoi(e->d_name)));
    }
    closedir(d);
  }
  return ids;
}
std::string mib(int64_t b) {
  char s[32];
  std::snprintf(s, sizeof(s), "%.1f MiB", static_cast<double>(b) / (1024.0 * 1024.0));
  return s;
}
}  // namespace

/// How long the writer sleeps when the queue is empty: it is not woken per message (see MessageQueue::push).
constexpr int64_t kWriterPollUs = 5000;
/// How often the write buffer is handed to the kernel (between the syncs).
constexpr int64_t kFlushUs = 100000;
/// The receive thread's batch: what arrives this long after a message is handled with it, in one wake-up.
constexpr int64_t kRxBatchUs = 2000;

struct Recorder::Impl {
  Options opt;
  std::string url, base_url;  ///< the URL used (with recv_buf_size), the one given
  int64_t want_buf = 0;       ///< recv_buf_size asked for
  int64_t session_id = 0, session_start = 0;
  MessageQueue queue;
  std::unique_ptr<lcm::LCM> rx, pub;
  std::unique_ptr<StatusReporter> status;
  std::thread rx_thread, wr_thread;
  std::atomic<bool> stop_rx{false}, rx_done{false};
  std::atomic<int64_t> own_echoes{0};
  std::string priority_note;
  SocketInfo sock;
  std::vector<pid_t> lcm_threads;  ///< threads LCM started for receiving
  std::atomic<bool> writer_nice_ok{false};
  // Metadata fixed for the run.
  std::string host, user, revision, lcm_version, options_json;
  // Writer-thread state (read by stop() after the join).
  std::unique_ptr<LogWriter> w;
  int file_index = 0;
  int64_t file_open_utime = 0, file_bus = 0, bus_before_file = 0;
  int64_t appended_bus = 0, last_ts = 0, status_seq = 0, fsyncs = 0;
  int64_t closed_bytes = 0, closed_lost_tagged = 0, closed_errors = 0, max_call_us = 0;
  int64_t reported_errors = 0, reported_cap_drops = 0, reported_kernel = 0, last_error_log_us = 0;
  int64_t next_rotate_retry = 0;
  int64_t status_event_bytes = 1024;  ///< size of the last RECORDER_STATUS event (room kept for the closing one)
  int64_t kernel_drops = -1;
  bool in_error = false;
  std::string last_error;
  std::vector<std::string> files;
  int exit_code = 0;

  explicit Impl(Options o) : opt(std::move(o)), queue(static_cast<int64_t>(opt.max_queue_mb * 1024 * 1024)) {}

  // The current file's counts plus those of the files closed before it (finishFile() moves them to closed_*;
  // w is replaced or reset right after).
  int64_t lostTagged() const { return closed_lost_tagged + (w ? w->lostTagged() : 0); }
  int64_t writeErrors() const { return closed_errors + (w ? w->writeErrors() : 0); }
  int64_t bytesWritten() const { return closed_bytes + (w ? w->bytes() : 0); }
  int64_t ownTs() const { return last_ts > 0 ? last_ts : nowUtime(); }

  void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    onBytes(channel, static_cast<const uint8_t*>(rbuf->data), rbuf->data_size, rbuf->recv_utime);
  }
  void onBytes(std::string_view channel, const uint8_t* d, size_t n, int64_t recv_utime) {
    // Our own RECORDER_STATUS, echoed by the bus: it is in the log already (written directly).
    if (n >= 32 && channel == channels::kRecorderStatus && static_cast<int64_t>(be64(d + 24)) == session_id) {
      own_echoes.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    if (channel == channels::kClockPing) {
      if (!ping_bus) answerPing(d, n);  // no answerer of its own (see startPingAnswerer): answered here
      if (!record_pings) return;        // answered only: not among --channels
    }
    if (channel == channels::kLogChunk && takeChunk(d, n, recv_utime)) return;
    enqueue(channel, d, n, recv_utime);
  }
  void enqueue(std::string_view channel, const uint8_t* d, size_t n, int64_t recv_utime) {
    QueuedMessage m;
    m.recv_utime = recv_utime;
    m.channel = std::string(channel);
    m.data.assign(d, d + n);
    queue.push(std::move(m), messageSeq(d, n));
  }

  // A log chunk on the bus (stock lcm-logplayer replaying a chunked log): its messages, recorded one by one at the
  // chunk's receive time (they were received then), counted and sequence-checked as messages of their channels.
  // A chunk that does not unpack is recorded as it came (its bytes kept; readers report it damaged) and counted.
  chunk::Unpacker chunk_unpacker;
  std::atomic<int64_t> bus_chunks{0}, bus_chunk_messages{0}, bus_chunk_left_out{0}, bus_chunks_bad{0};
  bool takeChunk(const uint8_t* d, size_t n, int64_t recv_utime) {
    std::string why;
    if (!chunk_unpacker.unpack(d, n, why)) {
      if (bus_chunks_bad.fetch_add(1, std::memory_order_relaxed) == 0)
        spdlog::error("a log chunk on {} does not unpack ({}): recorded as it came", channels::kLogChunk, why);
      return false;
    }
    int64_t taken = 0;
    for (size_t i = 0; i < chunk_unpacker.size(); ++i) {
      const chunk::Event& e = chunk_unpacker[i];
      if (!isWanted(e.channel)) continue;
      enqueue(e.channel, e.data, e.size, recv_utime);
      ++taken;
    }
    bus_chunks.fetch_add(1, std::memory_order_relaxed);
    bus_chunk_messages.fetch_add(taken, std::memory_order_relaxed);
    bus_chunk_left_out.fetch_add(static_cast<int64_t>(chunk_unpacker.size()) - taken, std::memory_order_relaxed);
    return true;
  }

  // The clock reference (docs/processes.md, Health and clocks): every CLOCK_PING is answered at once, from the
  // receive thread, with t2 = when the handler got it and t3 = just before the answer is published.
  bool record_pings = true;  ///< CLOCK_PING is among --channels (else it is answered, not recorded)
  void answerPing(const uint8_t* d, size_t n) {
    const int64_t t2 = nowUtime();
    const auto ping = decode<clock_ping_t>(d, n);
    if (!ping) return;
    clock_pong_t pong = ::mocart::answerPing(*ping, t2, 0, host, static_cast<int32_t>(getpid()));
    pong.utime = nowUtime();
    pub->publish(channels::kClockPong, &pong);
  }

  // Pings are answered at once by a thread of their own, on an LCM instance whose socket only CLOCK_PING reaches (a
  // kernel filter): the receive loop below takes the bus in batches, which would delay an answer by up to a batch.
  std::unique_ptr<lcm::LCM> ping_bus;
  std::thread ping_thread;
  void onPing(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    answerPing(static_cast<const uint8_t*>(rbuf->data), rbuf->data_size);
  }
  void pingLoop() {
    while (!stop_rx.load()) ping_bus->handleTimeout(100);
  }

  // On udpm the bus is read from a socket of the recorder's own (mocart/udpm_receiver.hpp), by the loop below: while
  // it sleeps between batches nothing wakes it, and a publisher's send wakes nobody here. Elsewhere (another
  // provider; $MOCART_BUS_LCM_RECEIVE=1) through LCM's subscription and receive thread.
  std::unique_ptr<UdpmReceiver> direct;
  std::optional<std::regex> wanted;  ///< --channels when not all (LCM's subscription anchors it: regex_match)
  std::unordered_map<std::string, bool> wanted_cache;  ///< per channel name: recorded (the receive thread's)
  bool isWanted(std::string_view channel) {
    if (!wanted) return true;
    auto it = wanted_cache.find(std::string(channel));
    if (it == wanted_cache.end())
      it = wanted_cache.emplace(std::string(channel), std::regex_match(channel.begin(), channel.end(), *wanted)).first;
    return it->second;
  }
  void onDirect(const BusMessage& m) {
    // A log chunk is taken whatever --channels says: its messages are filtered one by one (takeChunk).
    if (!isWanted(m.channel) && m.channel != channels::kClockPing && m.channel != channels::kLogChunk) return;
    onBytes(m.channel, m.data, m.size, m.recv_utime);
  }
  /// The socket's datagrams not recorded (read by the writer thread): malformed (not LCM's), and large messages
  /// given up with a fragment missing (each a lost message).
  std::atomic<int64_t> bus_malformed{0}, bus_incomplete{0};
  void noteBusCounts() {
    bus_malformed.store(direct->assembler().malformed(), std::memory_order_relaxed);
    bus_incomplete.store(direct->assembler().incomplete(), std::memory_order_relaxed);
  }
  void receiveLoop() {
    if (direct) {
      const BusSink sink = [this](const BusMessage& m) { onDirect(m); };
      batchLoop([this](int ms) { return direct->wait(ms); },
                [this, &sink] {
                  const int n = direct->drain(sink);
                  noteBusCounts();
                  return n;
                });
      return;
    }
    // LCM's receive thread reads ahead into LCM's queue (it grows rather than drop); a wait handles one message.
    batchLoop([this](int ms) { return rx->handleTimeout(ms) > 0; },
              [this] {
                int handled = 0;
                while (!stop_rx.load() && rx->handleTimeout(0) > 0) ++handled;
                return handled;
              });
  }

  /// One wake-up of the receive thread per batch, not per message: on an idle bus it waits for the first message
  /// (and costs nothing), on a busy one (the last batch was not empty) it sleeps kRxBatchUs and handles what came in
  /// one go (`drain`). The stamps are the kernel's arrival times, so batching changes none. At the stop it drains
  /// what is still held until 50 ms pass without a message (at most 2 s, in case a publisher never stops).
  template <class Wait, class Drain>
  void batchLoop(Wait wait, Drain drain) {
    bool busy = false;
    while (!stop_rx.load()) {
      if (!busy && !wait(100)) continue;
      std::this_thread::sleep_for(std::chrono::microseconds(kRxBatchUs));
      busy = drain() > 0;
    }
    const int64_t until = nowUtime() + 2000000;
    while (wait(50) && nowUtime() < until) drain();
    rx_done = true;
    queue.wake();
  }

  log_metadata_t metadata() const {
    log_metadata_t m;
    m.utime = nowUtime();
    m.session_id = session_id;
    m.file_index = file_index;
    m.session_start_utime = session_start;
    m.messages_before = bus_before_file;
    m.recorder = "mocart-record " MOCART_VERSION;
    m.mocart_revision = revision;
    m.lcm_version = lcm_version;
    m.host = host;
    m.user = user;
    m.pid = static_cast<int32_t>(getpid());
    m.lcm_url = url;
    m.channels = opt.channels;
    m.command_line = opt.command_line;
    m.options_json = options_json;
    return m;
  }

  recorder_status_t statusMessage(const std::string& state) {
    recorder_status_t s;
    s.utime = nowUtime();
    s.seq = status_seq++;
    s.session_id = session_id;
    s.file_index = file_index;
    s.state = state;
    const auto q = queue.stats();
    s.received = q.received;
    s.written = appended_bus - lostTagged();
    s.queued_messages = q.queued_messages;
    s.queued_bytes = q.queued_bytes;
    s.max_queued_bytes = q.max_queued_bytes;
    s.queue_cap_bytes = queue.capBytes();
    s.cap_drops = q.cap_drops;
    s.unwritten = lostTagged();
    s.write_errors = writeErrors();
    s.last_error = last_error;
    kernel_drops = kernelDrops(sock.inode);
    s.kernel_drops = kernel_drops;
    s.recv_buf_bytes = sock.recv_buf_bytes;
    s.bytes_written = bytesWritten();
    s.fsyncs = fsyncs;
    s.max_write_latency_us = std::max(max_call_us, w ? w->maxCallUs() : 0);
    s.own_echoes = own_echoes.load();
    for (const auto& [name, c] : queue.channels()) {
      s.channel.push_back(name);
      s.channel_received.push_back(c.received);
      s.channel_cap_drops.push_back(c.cap_drops);
      s.channel_seq_gaps.push_back(c.seq_gaps);
      s.channel_last_seq.push_back(c.last_seq);
    }
    s.num_channels = static_cast<int32_t>(s.channel.size());
    return s;
  }

  template <class T>
  void writeOwn(const char* channel, const T& msg) {
    std::vector<uint8_t> buf(static_cast<size_t>(msg.getEncodedSize()));
    msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
    if (std::strcmp(channel, channels::kRecorderStatus) == 0)
      status_event_bytes = static_cast<int64_t>(28 + 15 + buf.size());
    w->append(ownTs(), channel, buf.data(), buf.size(), false);
    checkErrors();
  }

  void checkErrors() {
    const int64_t errs = writeErrors();
    if (errs > reported_errors) {
      reported_errors = errs;
      if (w && !w->lastError().empty()) last_error = w->lastError();
      in_error = true;
      const int64_t now = nowUtime();
      if (now - last_error_log_us > 5000000) {
        last_error_log_us = now;
        spdlog::error("{} ({} write errors, {} messages not written so far; still receiving and counting)", last_error,
                      errs, lostTagged());
      }
    }
  }

  std::unique_ptr<LogWriter> openFile(int index) {
    LogWriter::Options wo;
    wo.exclusive = !opt.force;
    wo.chunks = opt.chunks;
    const std::string path = splitFileName(opt.out, index);
    if (!opt.force && ::access(path.c_str(), F_OK) == 0) {
      throw std::runtime_error("'" + path + "' exists: give a new name (or --force to overwrite it)");
    }
    return std::make_unique<LogWriter>(path, wo);
  }

  // The steps of Recorder::startBusAndThreads.
  void openReceiver();
  void sizeReceiveBuffer();
  void startReceiveThreads();
  void logStart() const;

  void startFile(std::unique_ptr<LogWriter> nw, int index) {
    w = std::move(nw);
    file_index = index;
    file_open_utime = nowUtime();
    file_bus = 0;
    bus_before_file = appended_bus;
    files.push_back(w->path());
    writeOwn(channels::kLogMetadata, metadata());
  }

  void finishFile() {
    w->sync();
    checkErrors();
    ++fsyncs;
    w->close();
    checkErrors();
    closed_bytes += w->fileBytes();
    closed_lost_tagged += w->lostTagged();
    closed_errors += w->writeErrors();
    max_call_us = std::max(max_call_us, w->maxCallUs());
  }

  void rotate() {
    const int64_t now = nowUtime();
    if (now < next_rotate_retry) return;
    std::unique_ptr<LogWriter> nw;
    try {
      nw = openFile(file_index + 1);
    } catch (const std::exception& e) {
      ++closed_errors;
      last_error = e.what();
      checkErrors();
      spdlog::error("cannot start the next file ({}); carrying on in {}", e.what(), w->path());
      next_rotate_retry = now + 1000000;
      return;
    }
    writeOwn(channels::kRecorderStatus, statusMessage(in_error ? "write_error" : "running"));
    finishFile();
    startFile(std::move(nw), file_index + 1);
    spdlog::info("now writing {}", w->path());
  }

  void writeMessage(const QueuedMessage& m) {
    if (file_bus > 0) {
      // Room is kept for the file's closing RECORDER_STATUS (it grows with the channels: twice the last one).
      const bool by_size =
          opt.split_mb > 0 &&
          w->bytes() + 28 + static_cast<int64_t>(m.channel.size() + m.data.size()) + 2 * status_event_bytes + 1024 >
              static_cast<int64_t>(opt.split_mb * 1e6);
      const bool by_time = opt.split_s > 0 && m.recv_utime - file_open_utime >= static_cast<int64_t>(opt.split_s * 1e6);
      if (by_size || by_time) rotate();
    }
    const bool ok = w->append(m.recv_utime, m.channel, m.data.data(), m.data.size(), true);
    ++appended_bus;
    ++file_bus;
    last_ts = std::max(last_ts, m.recv_utime);
    if (!ok) checkErrors();
  }

  void doSync() {
    const int64_t errs = writeErrors();
    const bool ok = w->sync();
    ++fsyncs;
    checkErrors();
    if (ok && in_error && writeErrors() == errs) {
      in_error = false;
      spdlog::warn("writing again after {} write errors; {} messages were not written", writeErrors(), lostTagged());
    }
  }

  void publishStatus(const recorder_status_t& s, bool final) {
    pub->publish(channels::kRecorderStatus, &s);
    status->in() = s.received;
    status->out() = s.written;
    status->errors() = s.write_errors;
    status->drops() = s.cap_drops + s.unwritten + std::max<int64_t>(0, s.kernel_drops) + bus_incomplete.load();
    int64_t gaps = 0;
    for (auto g : s.channel_seq_gaps) gaps += std::max<int64_t>(0, g);
    status->seqGaps() = gaps;
    status->set("cap_drops", s.cap_drops);
    status->set("unwritten", s.unwritten);
    status->set("kernel_drops", s.kernel_drops);
    status->set("queued_bytes", s.queued_bytes);
    status->set("max_queued_bytes", s.max_queued_bytes);
    status->set("recv_buf_bytes", s.recv_buf_bytes);
    status->set("file_index", s.file_index);
    status->set("own_echoes", s.own_echoes);
    status->set("bus_malformed", bus_malformed.load());
    status->set("bus_incomplete", bus_incomplete.load());
    status->setState(final ? "finished" : (in_error ? "write_error" : "running"));
    status->tick(final);
  }

  void periodicStatus() {
    auto s = statusMessage(in_error ? "write_error" : "running");
    writeOwn(channels::kRecorderStatus, s);
    publishStatus(s, false);
    if (s.cap_drops > reported_cap_drops) {
      spdlog::error("{} messages dropped at the memory cap ({}; --max-queue-mb)", s.cap_drops - reported_cap_drops,
                    mib(queue.capBytes()));
      reported_cap_drops = s.cap_drops;
    }
    if (s.kernel_drops > reported_kernel) {
      spdlog::error(
          "the kernel dropped {} datagrams on the recorder's socket (receive buffer {} B; raise "
          "--recv-buf-mb and net.core.rmem_max)",
          s.kernel_drops - reported_kernel, s.recv_buf_bytes);
      reported_kernel = s.kernel_drops;
    }
  }

  void writeLoop() {
    // Ahead of ordinary processes (a busy core would otherwise halve its share), below the real-time receive
    // threads: nice -10 when permitted.
    if (opt.priority > 0) writer_nice_ok = setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), -10) == 0;
    const int64_t sync_us = std::max<int64_t>(1000, static_cast<int64_t>(opt.fsync_s * 1e6));
    const int64_t status_us = std::max<int64_t>(10000, static_cast<int64_t>(opt.status_s * 1e6));
    // The buffer goes to the kernel every kFlushUs (what a killed process loses), to the disk every --fsync-s
    // (what a power loss loses).
    const int64_t flush_us = std::min<int64_t>(kFlushUs, sync_us);
    int64_t next_sync = nowUtime() + sync_us, next_status = nowUtime() + status_us, next_flush = nowUtime() + flush_us;
    std::deque<QueuedMessage> batch;
    for (;;) {
      const bool last_round = rx_done.load();
      const int64_t now = nowUtime();
      const int64_t wait = std::clamp<int64_t>(std::min({next_sync, next_status, next_flush}) - now, 0, kWriterPollUs);
      queue.popAll(batch, std::chrono::microseconds(last_round ? 0 : wait));
      int64_t n = 0, bytes = 0;
      // Syncs and statuses are due on time even inside a long batch (a writer behind the bus holds seconds).
      auto periodic = [&] {
        const int64_t t = nowUtime();
        if (t >= next_sync) {
          doSync();
          next_sync = t + sync_us;
          next_flush = t + flush_us;
        } else if (t >= next_flush) {
          if (!w->flush()) checkErrors();
          next_flush = t + flush_us;
        }
        if (t >= next_status) {
          periodicStatus();
          next_status = t + status_us;
        }
      };
      while (!batch.empty()) {
        const QueuedMessage& m = batch.front();
        writeMessage(m);
        ++n;
        bytes += m.cost();
        batch.pop_front();
        if (n == 256) {
          queue.release(n, bytes);
          n = bytes = 0;
          periodic();
        }
      }
      if (n) queue.release(n, bytes);
      periodic();
      if (last_round && queue.stats().queued_messages == 0) break;
    }
    // The closing summary: the last event of the last file. Flushed first, so that its counts are final for
    // every bus message (only the summary itself can still fail to be written).
    w->flush();
    checkErrors();
    auto s = statusMessage("stopped");
    writeOwn(channels::kRecorderSummary, s);
    finishFile();
    if (closed_errors > s.write_errors) {
      last_error = w->lastError();
      spdlog::error("the closing summary or the final sync failed: {}", last_error);
      s.write_errors = closed_errors;
      s.last_error = last_error;
    }
    s.unwritten = closed_lost_tagged;
    s.written = appended_bus - closed_lost_tagged;
    w.reset();  // its counts are in closed_*
    publishStatus(s, true);
    const int64_t lost = s.cap_drops + s.unwritten + std::max<int64_t>(0, s.kernel_drops) + bus_incomplete.load();
    exit_code = lost > 0 ? 1 : 0;
    if (bus_incomplete.load() > 0)
      spdlog::error("{} large messages lost a fragment on the bus and were not recorded", bus_incomplete.load());
    if (bus_malformed.load() > 0)
      spdlog::warn("{} datagrams on the bus's port were not LCM's and were skipped", bus_malformed.load());
    if (bus_chunks.load() > 0) {
      spdlog::info("{} log chunks from the bus ({}) recorded as their {} messages at their receive times{}",
                   bus_chunks.load(), channels::kLogChunk, bus_chunk_messages.load(),
                   bus_chunk_left_out.load()
                       ? fmt::format(" ({} not among --channels left out)", bus_chunk_left_out.load())
                       : std::string());
    }
    if (bus_chunks_bad.load() > 0)
      spdlog::error("{} log chunks from the bus did not unpack: recorded as they came", bus_chunks_bad.load());
    if (s.received != s.written + s.cap_drops + s.unwritten) {
      spdlog::error("accounting mismatch: received {} != written {} + cap drops {} + unwritten {}", s.received,
                    s.written, s.cap_drops, s.unwritten);
      exit_code = 1;
    }
    final_status = s;
  }

  recorder_status_t final_status;
};

Recorder::Recorder(Options opt) : impl_(new Impl(std::move(opt))) {}
Recorder::~Recorder() {
  if (impl_->rx_thread.joinable() || impl_->wr_thread.joinable()) stop();
  delete impl_;
}

void Recorder::start() {
  Impl& I = *impl_;
  const Options& o = I.opt;
  if (o.out.empty()) throw std::runtime_error("no output file given");
  if (o.max_queue_mb <= 0 || o.fsync_s <= 0 || o.status_s <= 0 || o.recv_buf_mb <= 0 || o.split_mb < 0 ||
      o.split_s < 0) {
    throw std::runtime_error("--max-queue-mb, --fsync-s, --status-s and --recv-buf-mb must be > 0, --split-* >= 0");
  }
  std::random_device rd;
  I.session_id = static_cast<int64_t>((uint64_t(rd()) << 32) ^ uint64_t(rd()) ^ uint64_t(nowUtime())) & INT64_MAX;
  I.session_start = nowUtime();
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  I.host = host;
  if (const passwd* pw = getpwuid(geteuid())) I.user = pw->pw_name;
  I.lcm_version = std::to_string(LCM_VERSION_MAJOR) + "." + std::to_string(LCM_VERSION_MINOR) + "." +
                  std::to_string(LCM_VERSION_PATCH);
  I.base_url = o.lcm_url;
  if (I.base_url.empty()) {
    if (const char* e = std::getenv("LCM_DEFAULT_URL")) I.base_url = e;
  }
  I.url = urlWithRecvBuf(I.base_url, static_cast<int64_t>(o.recv_buf_mb * 1024 * 1024), o.recv_buf_given);
  if (const auto a = udpmAddress(I.url)) I.want_buf = a->recv_buf_size;
  nlohmann::json j = {{"out", o.out},
                      {"lcm_url", I.url},
                      {"channels", o.channels},
                      {"recv_buf_mb", o.recv_buf_mb},
                      {"max_queue_mb", o.max_queue_mb},
                      {"fsync_s", o.fsync_s},
                      {"split_mb", o.split_mb},
                      {"split_s", o.split_s},
                      {"priority", o.priority},
                      {"status_s", o.status_s},
                      {"force", o.force},
                      {"chunks", o.chunks},
                      {"first_index", o.first_index}};
  if (!o.config_path.empty()) {
    std::ifstream in(o.config_path);
    std::stringstream text;
    text << in.rdbuf();
    j["config"] = o.config_path;
    j["config_yaml"] = text.str();
  }
  I.options_json = j.dump();

  // The first file before the bus (a recorder that cannot create its log must not pretend to record), then the
  // bus and the receive thread at once (a restarted recorder loses as little as possible), then the rest.
  auto first_file = I.openFile(o.first_index);
  try {
    startBusAndThreads(first_file);
  } catch (...) {
    // Leave no empty file behind that a retry (which refuses to overwrite) would trip over.
    const std::string path = splitFileName(o.out, o.first_index);
    first_file.reset();
    I.w.reset();
    struct stat st {};
    if (!o.force && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && st.st_size <= 4096) ::unlink(path.c_str());
    throw;
  }
}

/// The recording socket: our own UDP receiver (udpm and a regex std::regex reads), else LCM's subscription.
void Recorder::Impl::openReceiver() {
  // The pings are answered even when --channels leaves them out of the log.
  std::optional<std::regex> wanted_re;
  try {
    wanted_re.emplace(opt.channels, std::regex::extended);
    record_pings = std::regex_match(channels::kClockPing, *wanted_re);
  } catch (const std::regex_error&) {
    record_pings = true;  // a POSIX regex std::regex cannot read: LCM's subscription decides
  }
  if (wanted_re && opt.channels != ".*") wanted = wanted_re;  // also for a chunk's messages, on either path
  const char* lcm_rx = std::getenv("MOCART_BUS_LCM_RECEIVE");
  const auto addr = lcm_rx && std::string(lcm_rx) == "1" ? std::nullopt : udpmAddress(url);
  if (addr && wanted_re) {
    direct = std::make_unique<UdpmReceiver>(*addr);
    sock = findSocket(direct->fd(), 0);
  } else {
    rx = openBus(url);
    lcm::Subscription* sub = rx->subscribe(opt.channels, &Impl::onMessage, this);
    if (!sub) throw std::runtime_error("cannot subscribe to '" + opt.channels + "'");
    sub->setQueueCapacity(0);  // unlimited: the handler returns at once, LCM must never drop for us
    if (!isWanted(channels::kLogChunk)) rx->subscribe(channels::kLogChunk, &Impl::onMessage, this)->setQueueCapacity(0);
    const int lcm_fd = rx->getFileno();
    sock = findSocket(lcm_fd, udpmAddress(url).value_or(UdpmAddress{}).port);  // 0: no udpm socket
  }
}

/// The recording socket's receive buffer: raised past net.core.rmem_max if we may, a warning if it stays short.
void Recorder::Impl::sizeReceiveBuffer() {
  if (sock.fd < 0) {
    spdlog::warn("cannot find the recorder's UDP socket: receive buffer and kernel drops unknown");
    return;
  }
  const int64_t want = want_buf;
  if (want > 0 && sock.recv_buf_bytes < want) {
    // Capped at net.core.rmem_max. With CAP_NET_ADMIN (root) the buffer can be set past it on our socket only.
    const int v = static_cast<int>(std::min<int64_t>(want, INT32_MAX / 2));
    if (setsockopt(sock.fd, SOL_SOCKET, SO_RCVBUFFORCE, &v, sizeof(v)) == 0) {
      sock = findSocket(sock.fd, 0);
      spdlog::info("receive buffer set to {} B past net.core.rmem_max = {} (SO_RCVBUFFORCE, CAP_NET_ADMIN)",
                   sock.recv_buf_bytes, rmemMax());
    }
  }
  const int64_t got = sock.recv_buf_bytes;
  if (want > 0 && got < want) {
    spdlog::warn(
        "the kernel capped the socket receive buffer at {} B ({} asked; net.core.rmem_max = {}): "
        "raise it with `sysctl -w net.core.rmem_max={}`",
        got, want, rmemMax(), want);
  }
}

/// The receive thread (and the ping thread), real-time at --priority with LCM's own receive threads.
void Recorder::Impl::startReceiveThreads() {
  rx_thread = std::thread([this] { receiveLoop(); });
  if (ping_bus) ping_thread = std::thread([this] { pingLoop(); });
  if (opt.priority <= 0) {
    priority_note = "normal (--priority 0)";
    return;
  }
  sched_param sp{};
  sp.sched_priority = opt.priority;
  const int rc = pthread_setschedparam(rx_thread.native_handle(), SCHED_RR, &sp);
  if (ping_thread.joinable()) pthread_setschedparam(ping_thread.native_handle(), SCHED_RR, &sp);
  int lcm_ok = 0;
  for (pid_t tid : lcm_threads) lcm_ok += sched_setscheduler(tid, SCHED_RR, &sp) == 0 ? 1 : 0;
  priority_note = rc == 0 ? "SCHED_RR " + std::to_string(opt.priority) + " (and " + std::to_string(lcm_ok) +
                                " LCM-internal receive thread(s))"
                          : std::string("normal (SCHED_RR refused: ") + std::strerror(rc) + ")";
}

void Recorder::Impl::logStart() const {
  const Options& o = opt;
  spdlog::info(
      "recording {} ({}) from {} ({}) into {}; receive buffer {} B; receive thread {}; queue cap {}; sync every "
      "{} s{}",
      o.channels, revision, url, direct ? "its own socket, in batches" : "LCM's receive thread", o.out,
      sock.recv_buf_bytes, priority_note, mib(queue.capBytes()), o.fsync_s,
      o.split_mb > 0 || o.split_s > 0
          ? "; split at " + (o.split_mb > 0 ? std::to_string(o.split_mb) + " MB " : std::string()) +
                (o.split_s > 0 ? std::to_string(o.split_s) + " s" : std::string())
          : std::string());
}

void Recorder::startBusAndThreads(std::unique_ptr<LogWriter>& first_file) {
  Impl& I = *impl_;
  I.pub = openBus(I.base_url);
  I.status = std::make_unique<StatusReporter>(I.pub.get(), "mocart-record");
  I.status->setClockReference();
  const std::set<pid_t> tasks_before = threadIds();
  I.openReceiver();
  // LCM's udpm provider reads the socket in a thread of its own and hands messages over through a pipe (the fd
  // lcm_get_fileno gives): that thread is the one that must keep up with the kernel buffer, so it gets the
  // receive thread's priority too.
  // After the recording socket is found (findSocket looks for a UDP socket on the bus's port: the answerer's is one);
  // its LCM-internal thread gets the priority too, so that pings are answered as promptly as before.
  startPingAnswerer();
  if (!I.record_pings && !I.ping_bus && I.rx)
    I.rx->subscribe(channels::kClockPing, &Impl::onMessage, &I)->setQueueCapacity(0);
  for (pid_t tid : threadIds()) {
    if (tasks_before.count(tid)) continue;
    I.lcm_threads.push_back(tid);
  }
  I.sizeReceiveBuffer();
  // Signals go to the main thread only.
  sigset_t block, old;
  sigemptyset(&block);
  sigaddset(&block, SIGINT);
  sigaddset(&block, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &block, &old);
  I.startReceiveThreads();
  // Recording from here: say so on the bus at once (a restarted recorder is seen again by its first STATUS;
  // docs/cart.md, Restarts), before the slower rest (git, the first file's metadata). The writer thread, which
  // publishes the STATUS from then on, is not started yet.
  I.status->tick(true);
  I.revision = runCommand(std::string("git -C '") + MOCART_SOURCE_DIR + "' describe --always --dirty 2>/dev/null");
  if (I.revision.empty()) I.revision = MOCART_BUILD_REVISION;
  I.startFile(std::move(first_file), I.opt.first_index);
  if (!I.w->sync()) {
    const std::string err = I.w->lastError();
    I.stop_rx = true;
    I.rx_thread.join();
    if (I.ping_thread.joinable()) I.ping_thread.join();
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
    throw std::runtime_error(err);
  }
  I.wr_thread = std::thread([&I] { I.writeLoop(); });
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  I.logStart();
}

void Recorder::startPingAnswerer() {
  Impl& I = *impl_;
  // Not on memq:// (its instances never meet) or another provider than udpm: there the receive thread answers.
  const std::string u = I.base_url.empty() ? std::string("udpm://") : I.base_url;
  if (u.rfind("udpm://", 0) != 0) return;
  try {
    const std::set<int> before = datagramSocketFds();
    I.ping_bus = openBus(I.base_url);
    I.ping_bus->subscribe(channels::kClockPing, &Impl::onPing, &I)->setQueueCapacity(0);
    if (filterNewBusSockets(before, {channels::kClockPing}) == 0)
      spdlog::debug("ping answerer: no kernel filter on its socket (it reads the whole bus)");
  } catch (const std::exception& e) {
    I.ping_bus.reset();
    spdlog::warn("no ping answerer of its own ({}): the receive thread answers", e.what());
  }
}

int Recorder::stop() {
  Impl& I = *impl_;
  I.stop_rx = true;
  if (I.rx_thread.joinable()) I.rx_thread.join();
  if (I.ping_thread.joinable()) I.ping_thread.join();
  I.rx_done = true;
  I.queue.wake();
  if (I.wr_thread.joinable()) I.wr_thread.join();
  return I.exit_code;
}

std::string Recorder::summaryLine() const {
  const recorder_status_t& s = impl_->final_status;
  std::string files;
  for (const auto& f : impl_->files) files += (files.empty() ? "" : ", ") + f;
  return "received " + std::to_string(s.received) + ", written " + std::to_string(s.written) + ", cap drops " +
         std::to_string(s.cap_drops) + ", unwritten " + std::to_string(s.unwritten) + ", kernel drops " +
         std::to_string(s.kernel_drops) + ", write errors " + std::to_string(s.write_errors) + ", max queued " +
         mib(s.max_queued_bytes) + ", own status echoes " + std::to_string(s.own_echoes) + "; " +
         std::to_string(impl_->files.size()) + " file(s): " + files;
}

int nextFreeIndex(const std::string& base) {
  // Split files are numbered without holes; a gap of a few would mean files were moved away: look past it.
  int next = 0;
  for (int i = 0, missing = 0; missing < 16; ++i) {
    if (::access(splitFileName(base, i).c_str(), F_OK) == 0) {
      next = i + 1, missing = 0;
    } else {
      ++missing;
    }
  }
  return next;
}

int recordUntilStopped(Options o) {
  if (!o.config_path.empty()) {
    const SessionConfig cfg = loadSessionConfig(o.config_path);  // a bad config stops the recorder at start
    if (o.lcm_url.empty()) o.lcm_url = cfg.lcm_url;
  }
  if (o.join_session) {
    // The cart's session names the folder; restarted in it, continue in the next file (never overwrite one).
    const auto bus = openBus(o.lcm_url);
    const auto session = joinSession(*bus, 30.0);
    if (!session) return kExitOk;  // stopped while waiting
    const std::string dir = o.out + "/" + session->session_id;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw InputError(dir + ": cannot create the session folder: " + ec.message());
    o.out = dir + "/session.lcmlog";
    o.first_index = nextFreeIndex(o.out);
    if (o.first_index > 0) {
      spdlog::warn("restarted in session {}: {} file(s) already there, continuing in {}", session->session_id,
                   o.first_index, splitFileName(o.out, o.first_index));
    }
  }
  Recorder rec(o);
  rec.start();
  while (!stopRequested()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  spdlog::info("stopping: draining the queue, writing the summary");
  const int rc = rec.stop();
  (rc == 0 ? spdlog::info("stopped: {}", rec.summaryLine())
           : spdlog::error("stopped with losses: {}", rec.summaryLine()));
  logCpuUsage();
  return rc;
}

}  // namespace mocart::recorder
