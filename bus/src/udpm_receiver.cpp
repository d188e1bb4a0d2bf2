#include "mocart/udpm_receiver.hpp"

#include "mocart/bus_filter.hpp"
#include "mocart/core/bytes.hpp"
#include "mocart/lcm_datagram.hpp"
#include "mocart/process.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace mocart {

namespace {
using lcm_datagram::kFragmentHeader;
using lcm_datagram::kMagicFragment;
using lcm_datagram::kMagicShort;
using lcm_datagram::kShortHeader;
constexpr char kDefaultUrl[] = "udpm://239.255.76.67:7667";

/// The channel at the start of [p, p + n): its length, or npos without a NUL within LCM's limit.
size_t channelLength(const uint8_t* p, size_t n) {
  const size_t limit = std::min(n, LcmAssembler::kMaxChannel + 1);
  const void* nul = std::memchr(p, 0, limit);
  return nul ? static_cast<size_t>(static_cast<const uint8_t*>(nul) - p) : std::string::npos;
}

/// A whole decimal number in [lo, hi], or nothing.
std::optional<long> number(const std::string& s, long lo, long hi) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0' || v < lo || v > hi) return std::nullopt;
  return v;
}
}  // namespace

std::optional<UdpmAddress> udpmAddress(const std::string& given) {
  std::string url = given;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = env && *env ? env : kDefaultUrl;
  }
  const size_t scheme = url.find("://");
  if (url.compare(0, scheme, "udpm") != 0 || scheme == std::string::npos) return std::nullopt;
  const size_t q = url.find('?', scheme + 3);
  std::string network = url.substr(scheme + 3, q == std::string::npos ? std::string::npos : q - scheme - 3);
  if (network.empty()) network = "239.255.76.67:7667";
  UdpmAddress a;
  const size_t colon = network.find(':');
  const std::string host = network.substr(0, colon);
  in_addr group{};
  if (inet_pton(AF_INET, host.c_str(), &group) != 1 || !IN_MULTICAST(ntohl(group.s_addr))) {
    throw InputError("LCM URL '" + url + "': '" + host + "' is not an IPv4 multicast group");
  }
  a.group = group.s_addr;
  a.port = 7667;
  if (colon != std::string::npos) {
    const auto port = number(network.substr(colon + 1), 1, 65535);
    if (!port) throw InputError("LCM URL '" + url + "': port '" + network.substr(colon + 1) + "' is not 1-65535");
    a.port = static_cast<uint16_t>(*port);
  }
  if (q != std::string::npos) {
    std::string rest = url.substr(q + 1);
    size_t at = 0;
    while (at <= rest.size()) {
      const size_t amp = rest.find('&', at);
      const std::string kv = rest.substr(at, amp == std::string::npos ? std::string::npos : amp - at);
      const size_t eq = kv.find('=');
      if (eq != std::string::npos && kv.compare(0, eq, "recv_buf_size") == 0) {
        const auto v = number(kv.substr(eq + 1), 0, 1L << 30);
        if (!v)
          throw InputError("LCM URL '" + url + "': recv_buf_size '" + kv.substr(eq + 1) + "' is not 0-2^30 bytes");
        a.recv_buf_size = static_cast<int>(*v);
      }
      if (amp == std::string::npos) break;
      at = amp + 1;
    }
  }
  a.text = host + ":" + std::to_string(a.port);
  return a;
}

// ------------------------------------------------------------------------------------------------- assembler

void LcmAssembler::add(uint64_t sender, const uint8_t* d, size_t n, int64_t recv_utime, const BusSink& sink) {
  ++datagrams_;
  if (n < kShortHeader) {
    ++malformed_;
    return;
  }
  const uint32_t magic = be32(d);
  if (magic == kMagicFragment) {
    fragment(sender, d, n, recv_utime, sink);
    return;
  }
  if (magic != kMagicShort) {
    ++malformed_;
    return;
  }
  const size_t len = channelLength(d + kShortHeader, n - kShortHeader);
  if (len == std::string::npos || len == 0) {
    ++malformed_;
    return;
  }
  const size_t body = kShortHeader + len + 1;
  BusMessage m;
  m.channel = std::string_view(reinterpret_cast<const char*>(d + kShortHeader), len);
  m.data = d + body;
  m.size = n - body;
  m.recv_utime = recv_utime;
  ++messages_;
  sink(m);
}

void LcmAssembler::fragment(uint64_t sender, const uint8_t* d, size_t n, int64_t recv_utime, const BusSink& sink) {
  if (n < kFragmentHeader) {
    ++malformed_;
    return;
  }
  const uint32_t seqno = be32(d + 4), size = be32(d + 8), offset = be32(d + 12);
  const uint16_t no = be16(d + 16), count = be16(d + 18);
  if (size > kMaxMessage || count == 0 || no >= count) {
    ++malformed_;
    return;
  }
  const uint8_t* payload = d + kFragmentHeader;
  size_t payload_n = n - kFragmentHeader;
  std::string_view channel;
  if (no == 0) {  // the first fragment carries the channel before its data
    const size_t len = channelLength(payload, payload_n);
    if (len == std::string::npos || len == 0) {
      ++malformed_;
      return;
    }
    channel = std::string_view(reinterpret_cast<const char*>(payload), len);
    payload += len + 1;
    payload_n -= len + 1;
  }
  if (uint64_t{offset} + payload_n > size) {
    ++malformed_;
    return;
  }
  // One message in reassembly per sender: LCM sends a message's fragments together, so a sender's next message
  // means its last one lost a fragment.
  auto it = std::find_if(partial_.begin(), partial_.end(), [&](const Partial& p) { return p.sender == sender; });
  if (it != partial_.end() && (it->seqno != seqno || it->data.size() != size || it->got.size() != count)) {
    ++incomplete_;
    partial_.erase(it);
    it = partial_.end();
  }
  if (it == partial_.end()) {
    // Bounded as LCM bounds its own (MAX_NUM_FRAG_BUFS, MAX_FRAG_BUF_TOTAL_SIZE): the oldest are given up first. A
    // message larger than the byte bound alone is still taken.
    auto bytes = [this] {
      size_t b = 0;
      for (const Partial& p : partial_) b += p.data.size();
      return b;
    };
    while (!partial_.empty() && (partial_.size() >= kMaxOpen || bytes() + size > kMaxOpenBytes)) {
      ++incomplete_;
      partial_.erase(partial_.begin());
    }
    Partial p;
    p.sender = sender;
    p.seqno = seqno;
    p.remaining = count;
    p.data.resize(size);
    p.got.assign(count, 0);
    partial_.push_back(std::move(p));
    it = partial_.end() - 1;
  }
  Partial& p = *it;
  if (p.got[no]) {
    ++malformed_;  // a repeated fragment: the first copy counts
    return;
  }
  p.got[no] = 1;
  if (no == 0) {
    p.channel.assign(channel.data(), channel.size());
    p.have_channel = true;
  }
  if (payload_n > 0) std::memcpy(p.data.data() + offset, payload, payload_n);
  p.last_utime = std::max(p.last_utime, recv_utime);
  if (--p.remaining > 0) return;
  Partial done = std::move(p);
  partial_.erase(it);
  BusMessage m;
  m.channel = done.channel;
  m.data = done.data.data();
  m.size = done.data.size();
  m.recv_utime = done.last_utime;
  ++messages_;
  sink(m);
}

// -------------------------------------------------------------------------------------------------- receiver

namespace {
constexpr unsigned kBatch = 32;           ///< datagrams per recvmmsg
constexpr size_t kDatagramBytes = 65536;  ///< the largest UDP payload fits
}  // namespace

struct UdpmReceiver::Buffers {
  std::vector<uint8_t> data = std::vector<uint8_t>(kBatch * kDatagramBytes);
  mmsghdr msgs[kBatch]{};
  iovec iov[kBatch]{};
  sockaddr_in from[kBatch]{};
  alignas(cmsghdr) char control[kBatch][CMSG_SPACE(sizeof(timeval))]{};
};

UdpmReceiver::UdpmReceiver(const UdpmAddress& addr, const std::vector<std::string>& channels)
    : bufs_(std::make_unique<Buffers>()) {
  auto fail = [&](const std::string& what) {
    const std::string err = std::strerror(errno);
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("udpm receiver on " + addr.text + ": " + what + ": " + err);
  };
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("socket");
  const int one = 1;
  if (setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one)) != 0) fail("SO_REUSEADDR");
  if (addr.recv_buf_size > 0) {
    if (setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &addr.recv_buf_size, sizeof(addr.recv_buf_size)) != 0) fail("SO_RCVBUF");
    // Capped at net.core.rmem_max; with CAP_NET_ADMIN the buffer can be set past it on this socket only.
    if (recvBufBytes() < addr.recv_buf_size)
      setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &addr.recv_buf_size, sizeof(addr.recv_buf_size));
  }
  if (setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMP, &one, sizeof(one)) != 0) fail("SO_TIMESTAMP");
  // Before bind: no datagram of another channel reaches the socket at all.
  if (!channels.empty()) filtered_ = attachLcmChannelFilter(fd_, channels);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = addr.group;  // bound to the group, as LCM binds on Linux: only the bus's datagrams
  a.sin_port = htons(addr.port);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0) fail("bind");
  ip_mreq mreq{};
  mreq.imr_multiaddr.s_addr = addr.group;
  mreq.imr_interface.s_addr = htonl(INADDR_ANY);
  if (setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof(mreq)) != 0)
    fail("IP_ADD_MEMBERSHIP (is there a multicast route? ip route add 224.0.0.0/4 dev lo)");
  Buffers& b = *bufs_;
  for (unsigned i = 0; i < kBatch; ++i) {
    b.iov[i].iov_base = b.data.data() + i * kDatagramBytes;
    b.iov[i].iov_len = kDatagramBytes;
  }
}

UdpmReceiver::~UdpmReceiver() {
  if (fd_ >= 0) ::close(fd_);
}

int UdpmReceiver::recvBufBytes() const {
  int v = 0;
  socklen_t len = sizeof(v);
  return getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &v, &len) == 0 ? v / 2 : -1;
}

bool UdpmReceiver::wait(int timeout_ms) const {
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN);
}

int UdpmReceiver::drain(const BusSink& sink) {
  Buffers& b = *bufs_;
  const int64_t before = asm_.messages();
  for (;;) {
    for (unsigned i = 0; i < kBatch; ++i) {
      msghdr& h = b.msgs[i].msg_hdr;
      h.msg_name = &b.from[i];
      h.msg_namelen = sizeof(b.from[i]);
      h.msg_iov = &b.iov[i];
      h.msg_iovlen = 1;
      h.msg_control = b.control[i];
      h.msg_controllen = sizeof(b.control[i]);
      h.msg_flags = 0;
    }
    const int got = ::recvmmsg(fd_, b.msgs, kBatch, MSG_DONTWAIT, nullptr);
    if (got < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      if (errno == EINTR) continue;
      ++read_errors_;
      break;
    }
    for (int i = 0; i < got; ++i) {
      const msghdr& h = b.msgs[i].msg_hdr;
      int64_t stamp = 0;
      for (cmsghdr* c = CMSG_FIRSTHDR(&h); c; c = CMSG_NXTHDR(const_cast<msghdr*>(&h), c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP) {
          timeval tv{};
          std::memcpy(&tv, CMSG_DATA(c), sizeof(tv));
          stamp = int64_t{tv.tv_sec} * 1000000 + tv.tv_usec;
        }
      }
      if (stamp == 0) stamp = nowUtime();
      const uint64_t sender = (uint64_t{b.from[i].sin_addr.s_addr} << 16) | b.from[i].sin_port;
      if (h.msg_flags & MSG_TRUNC) {
        asm_.add(sender, nullptr, 0, stamp, sink);  // counted as malformed: larger than any LCM datagram
        continue;
      }
      asm_.add(sender, static_cast<const uint8_t*>(b.iov[i].iov_base), b.msgs[i].msg_len, stamp, sink);
    }
    if (static_cast<unsigned>(got) < kBatch) break;
  }
  return static_cast<int>(asm_.messages() - before);
}

}  // namespace mocart
