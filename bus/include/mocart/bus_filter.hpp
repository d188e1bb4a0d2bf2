// A kernel socket filter for an LCM udpm receive socket: only the channels a process subscribes to reach it.
// On udpm every LCM instance that subscribes to anything receives every datagram of the bus: its receive thread
// reads each one and LCM drops those no subscription matches. The estimator takes 3 sensor channels out of
// everything (its own outputs, the world markers, STATUS, the recorder's events): with this filter the kernel drops
// the rest before a copy, a wake-up or a read (bench/README.md, "CPU of the live processes").
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

namespace mocart {

/// One instruction of a classic BPF program (the layout of struct sock_filter), so that callers and tests need no
/// kernel header.
struct BpfInstruction {
  uint16_t code;
  uint8_t jt, jf;
  uint32_t k;
};

/// The program: a short LCM message (magic "LC02") passes if its channel is exactly one of `channels`; every
/// fragment of a large message (magic "LC03") passes (its later fragments name no channel: LCM itself drops the
/// unwanted ones); anything else is dropped. On a UDP socket the program sees the UDP header first (8 bytes), then
/// LCM's header (magic, sequence number), then the NUL-terminated channel at offset 16. The channels are compared
/// shortest first, so no comparison reads past the end of a message on a shorter wanted channel. Empty (no
/// filter possible) if `channels` is empty, a name is empty or the program's jumps do not fit.
std::vector<BpfInstruction> lcmChannelFilter(std::vector<std::string> channels);

/// The process's open datagram sockets (file descriptors): LCM's udpm provider opens its receive socket at an
/// instance's first subscription, so the sockets that appear across it are that instance's.
std::set<int> datagramSocketFds();

/// Attaches lcmChannelFilter(channels) to the socket fd; false if it was not (no program possible, the kernel
/// refused, or $MOCART_BUS_NOFILTER=1, a diagnostic switch for the CPU benchmark's before/after).
bool attachLcmChannelFilter(int fd, const std::vector<std::string>& channels);

/// Attaches lcmChannelFilter(channels) to every IPv4 datagram socket not in `before`; returns how many (0 on
/// memq:// or when the filter cannot be built or attached). $MOCART_BUS_NOFILTER=1 (a diagnostic switch, for the
/// CPU benchmark's before/after): none.
int filterNewBusSockets(const std::set<int>& before, const std::vector<std::string>& channels);

}  // namespace mocart
