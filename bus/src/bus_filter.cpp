#include "mocart/bus_filter.hpp"

#include "mocart/lcm_datagram.hpp"

#include <dirent.h>
#include <linux/filter.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>

namespace mocart {

static_assert(sizeof(BpfInstruction) == sizeof(sock_filter), "BpfInstruction is struct sock_filter");
static_assert(offsetof(BpfInstruction, k) == offsetof(sock_filter, k), "BpfInstruction is struct sock_filter");

namespace {
constexpr uint32_t kUdpHeader = 8;                                            // the filter sees the UDP header first
constexpr uint32_t kChannelOffset = kUdpHeader + lcm_datagram::kShortHeader;  // after magic and sequence number
using lcm_datagram::kMagicFragment;
using lcm_datagram::kMagicShort;
constexpr uint16_t kLdW = BPF_LD | BPF_W | BPF_ABS, kLdH = BPF_LD | BPF_H | BPF_ABS, kLdB = BPF_LD | BPF_B | BPF_ABS;
constexpr uint16_t kJeq = BPF_JMP | BPF_JEQ | BPF_K, kRet = BPF_RET | BPF_K;

/// A comparison of 4, 2 or 1 bytes of the channel (its NUL included) at an offset.
struct Compare {
  uint16_t load;
  uint32_t offset, value;
};
std::vector<Compare> compares(const std::string& name) {
  std::string s = name;
  s.push_back('\0');
  std::vector<Compare> v;
  size_t i = 0;
  auto be = [&](size_t n) {
    uint32_t x = 0;
    for (size_t j = 0; j < n; ++j) x = (x << 8) | static_cast<uint8_t>(s[i + j]);
    return x;
  };
  while (i < s.size()) {
    const size_t left = s.size() - i;
    const size_t n = left >= 4 ? 4 : left >= 2 ? 2 : 1;
    v.push_back({n == 4 ? kLdW : n == 2 ? kLdH : kLdB, kChannelOffset + static_cast<uint32_t>(i), be(n)});
    i += n;
  }
  return v;
}
}  // namespace

std::vector<BpfInstruction> lcmChannelFilter(std::vector<std::string> channels) {
  if (channels.empty()) return {};
  for (const auto& c : channels)
    if (c.empty() || c.find('\0') != std::string::npos) return {};
  std::stable_sort(channels.begin(), channels.end(),
                   [](const std::string& a, const std::string& b) { return a.size() < b.size(); });
  channels.erase(std::unique(channels.begin(), channels.end()), channels.end());
  std::vector<std::vector<Compare>> blocks;
  size_t body = 0;
  for (const auto& c : channels) {
    blocks.push_back(compares(c));
    body += 2 * blocks.back().size();  // a load and a jump per comparison
  }
  // [0] load magic, [1] LC03 -> accept, [2] not LC02 -> drop, the blocks, then drop, accept.
  const size_t n = 3 + body + 2, drop = n - 2, accept = n - 1;
  auto rel = [](size_t from, size_t to) { return to - from - 1; };  // a jump's offset from the instruction at `from`
  if (rel(1, accept) > 255 || rel(2, drop) > 255) return {};
  std::vector<BpfInstruction> p;
  p.reserve(n);
  p.push_back({kLdW, 0, 0, kUdpHeader});
  p.push_back({kJeq, static_cast<uint8_t>(rel(1, accept)), 0, kMagicFragment});
  p.push_back({kJeq, 0, static_cast<uint8_t>(rel(2, drop)), kMagicShort});
  size_t at = 3;
  for (const auto& b : blocks) {
    const size_t next_block = at + 2 * b.size();  // where a mismatch goes (the drop after the last block)
    for (size_t i = 0; i < b.size(); ++i) {
      const size_t jump = at + 1;
      const bool last = i + 1 == b.size();
      const size_t jt = last ? rel(jump, accept) : 0, jf = rel(jump, next_block);
      if (jt > 255 || jf > 255) return {};
      p.push_back({b[i].load, 0, 0, b[i].offset});
      p.push_back({kJeq, static_cast<uint8_t>(jt), static_cast<uint8_t>(jf), b[i].value});
      at += 2;
    }
  }
  p.push_back({kRet, 0, 0, 0});            // drop
  p.push_back({kRet, 0, 0, 0xffffffffu});  // accept the whole datagram
  return p;
}

std::set<int> datagramSocketFds() {
  std::set<int> fds;
  DIR* d = opendir("/proc/self/fd");
  if (!d) return fds;
  while (dirent* e = readdir(d)) {
    const int fd = std::atoi(e->d_name);
    if (fd <= 2) continue;
    int type = 0;
    socklen_t len = sizeof(type);
    if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &len) == 0 && type == SOCK_DGRAM) fds.insert(fd);
  }
  closedir(d);
  return fds;
}

bool attachLcmChannelFilter(int fd, const std::vector<std::string>& channels) {
  if (const char* off = std::getenv("MOCART_BUS_NOFILTER"); off && std::strcmp(off, "1") == 0) return false;
  std::vector<BpfInstruction> code = lcmChannelFilter(channels);
  if (code.empty()) return false;
  sock_fprog prog{static_cast<unsigned short>(code.size()), reinterpret_cast<sock_filter*>(code.data())};
  return setsockopt(fd, SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof(prog)) == 0;
}

int filterNewBusSockets(const std::set<int>& before, const std::vector<std::string>& channels) {
  int attached = 0;
  for (int fd : datagramSocketFds()) {
    if (before.count(fd)) continue;
    sockaddr_in a{};
    socklen_t len = sizeof(a);
    if (getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0 || a.sin_family != AF_INET) continue;
    if (attachLcmChannelFilter(fd, channels)) ++attached;
  }
  return attached;
}

}  // namespace mocart
