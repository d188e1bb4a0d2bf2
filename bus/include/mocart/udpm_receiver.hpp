// LCM's udpm transport, received by the thread that handles the messages (bench/README.md, "CPU of the live
// processes"). LCM's own receive path costs two wake-ups per message: its receive thread reads the socket, queues
// the message and writes to a pipe, then the handling thread wakes on that pipe. A process that reads its own
// socket takes one wake-up per message (the estimator), or one per batch (the recorder, which sleeps between
// batches: while it sleeps, a publisher's send wakes nobody). Publishing stays LCM's (lcm::LCM::publish); what is
// read here is LCM's wire format exactly (short messages "LC02", fragments "LC03"; REFERENCE.md, LCM
// docs "UDP Multicast Protocol"), from a socket set up the way LCM sets up its own, so both share the bus.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mocart {

/// What a receiver needs of an LCM udpm URL.
struct UdpmAddress {
  uint32_t group = 0;     ///< multicast group, network byte order
  uint16_t port = 0;      ///< host byte order
  int recv_buf_size = 0;  ///< SO_RCVBUF asked for (the URL's recv_buf_size); 0: the kernel's default
  std::string text;       ///< "GROUP:PORT", for messages
};

/// The udpm address of `url` as lcm::LCM(url) reads it: "" is $LCM_DEFAULT_URL, else LCM's default
/// (udpm://239.255.76.67:7667). std::nullopt when the URL names another provider (memq://, file://, udp://, ...).
/// Throws InputError for a udpm URL with a bad group, port or recv_buf_size.
std::optional<UdpmAddress> udpmAddress(const std::string& url);

/// One LCM message. Channel and payload point into the receiver's buffers: valid during the callback only.
struct BusMessage {
  std::string_view channel;
  const uint8_t* data = nullptr;
  size_t size = 0;
  int64_t recv_utime = 0;  ///< the kernel's arrival stamp (SO_TIMESTAMP); a large message's is its last fragment's
};
using BusSink = std::function<void(const BusMessage&)>;

/// LCM datagrams to messages: a short message is one datagram; a large one is reassembled from its fragments,
/// per sending socket. Pure (no socket): fuzzed by fuzz_lcm_datagram.
class LcmAssembler {
 public:
  /// One datagram from the socket `sender` (its address and port), received at recv_utime: sink gets each message
  /// it completes. Anything that is not an LCM datagram, or a fragment inconsistent with its message, is counted in
  /// malformed() and skipped.
  void add(uint64_t sender, const uint8_t* d, size_t n, int64_t recv_utime, const BusSink& sink);

  int64_t datagrams() const { return datagrams_; }
  int64_t messages() const { return messages_; }
  /// Datagrams skipped: too short, unknown magic, channel without its NUL or longer than LCM's 63 bytes, a fragment
  /// outside its message or repeated.
  int64_t malformed() const { return malformed_; }
  /// Large messages given up with fragments missing: a sender started its next one first, or too many (or too many
  /// bytes) were open. Each is a lost message.
  int64_t incomplete() const { return incomplete_; }
  /// Large messages still waiting for fragments.
  size_t open() const { return partial_.size(); }

  static constexpr size_t kMaxChannel = 63;           ///< LCM_MAX_CHANNEL_NAME_LENGTH
  static constexpr uint32_t kMaxMessage = 1u << 28;   ///< LCM_MAX_MESSAGE_SIZE
  static constexpr size_t kMaxOpen = 16;              ///< large messages in reassembly at once (oldest dropped)
  static constexpr size_t kMaxOpenBytes = 16u << 20;  ///< their bytes at most (LCM's MAX_FRAG_BUF_TOTAL_SIZE)

 private:
  struct Partial {
    uint64_t sender = 0;
    uint32_t seqno = 0;
    uint16_t remaining = 0;
    bool have_channel = false;
    std::string channel;
    std::vector<uint8_t> data;
    std::vector<uint8_t> got;  ///< per fragment number: 1 once received
    int64_t last_utime = 0;
  };
  void fragment(uint64_t sender, const uint8_t* d, size_t n, int64_t recv_utime, const BusSink& sink);
  std::vector<Partial> partial_;
  int64_t datagrams_ = 0, messages_ = 0, malformed_ = 0, incomplete_ = 0;
};

/// A udpm receive socket of the process's own, read in batches with recvmmsg.
class UdpmReceiver {
 public:
  /// Joins `addr`'s group as LCM does (bound to the group and port with SO_REUSEADDR, SO_TIMESTAMP, the receive
  /// buffer asked for; past net.core.rmem_max with SO_RCVBUFFORCE where permitted). Non-empty `channels`: a kernel
  /// filter (lcmChannelFilter) lets only those channels reach the socket. Throws std::runtime_error naming the call
  /// that failed (no multicast route, for one).
  explicit UdpmReceiver(const UdpmAddress& addr, const std::vector<std::string>& channels = {});
  ~UdpmReceiver();
  UdpmReceiver(const UdpmReceiver&) = delete;
  UdpmReceiver& operator=(const UdpmReceiver&) = delete;

  int fd() const { return fd_; }
  /// The receive buffer the kernel granted (bytes; what it reports, halved: the doubling is its bookkeeping).
  int recvBufBytes() const;
  bool filtered() const { return filtered_; }

  /// Waits up to timeout_ms for a datagram; false on timeout or a signal.
  bool wait(int timeout_ms) const;
  /// Reads every datagram queued now, without waiting, and gives sink each message completed; returns how many.
  int drain(const BusSink& sink);

  const LcmAssembler& assembler() const { return asm_; }
  int64_t readErrors() const { return read_errors_; }

 private:
  struct Buffers;
  int fd_ = -1;
  bool filtered_ = false;
  std::unique_ptr<Buffers> bufs_;
  LcmAssembler asm_;
  int64_t read_errors_ = 0;
};

}  // namespace mocart
