// LCM's UDP multicast datagram format (lcm/lcm_udpm.c): what the receiver parses and the socket filter matches.
#pragma once

#include <cstddef>
#include <cstdint>

namespace mocart::lcm_datagram {

inline constexpr uint32_t kMagicShort = 0x4c433032;     ///< "LC02": a whole message in one datagram
inline constexpr uint32_t kMagicFragment = 0x4c433033;  ///< "LC03": one fragment of a larger message
inline constexpr size_t kShortHeader = 8;               ///< magic, sequence number
inline constexpr size_t kFragmentHeader = 20;  ///< magic, sequence number, size, offset, fragment no, fragments

}  // namespace mocart::lcm_datagram
