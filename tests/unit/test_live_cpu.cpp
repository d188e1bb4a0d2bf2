// The live processes' CPU budget (bench/README.md, "CPU of the live processes"): the kernel filter that keeps the
// rest of the bus away from the estimator's socket, and the one format of the CPU line every live process logs.
#include "mocart/bus_filter.hpp"
#include "mocart/process.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

using namespace mocart;

namespace {
/// An LCM short message (LC02, sequence number, NUL-terminated channel, payload) as a datagram's bytes.
std::vector<uint8_t> lcmShort(const std::string& channel, size_t payload = 32, uint32_t magic = 0x4c433032) {
  std::vector<uint8_t> d;
  for (int i = 3; i >= 0; --i) d.push_back(static_cast<uint8_t>(magic >> (8 * i)));
  for (int i = 0; i < 4; ++i) d.push_back(0x07);  // sequence number
  d.insert(d.end(), channel.begin(), channel.end());
  d.push_back(0);
  d.insert(d.end(), payload, 0xab);
  return d;
}

/// A UDP socket on 127.0.0.1 with the filter attached (not the LCM bus: a unicast socket pair of the test's own).
struct FilteredSocket {
  int rx = -1, tx = -1, attached = 0;
  sockaddr_in addr{};
  explicit FilteredSocket(const std::vector<std::string>& channels) {
    const std::set<int> before = datagramSocketFds();
    rx = socket(AF_INET, SOCK_DGRAM, 0);
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    addr.sin_port = 0;
    bind(rx, reinterpret_cast<sockaddr*>(&addr), sizeof(addr));
    socklen_t len = sizeof(addr);
    getsockname(rx, reinterpret_cast<sockaddr*>(&addr), &len);
    attached = filterNewBusSockets(before, channels);
    tx = socket(AF_INET, SOCK_DGRAM, 0);
  }
  ~FilteredSocket() {
    close(rx);
    close(tx);
  }
  /// Sends the datagram; true if it reached the receiving socket (loopback delivers before sendto returns).
  bool passes(const std::vector<uint8_t>& d) {
    sendto(tx, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr));
    uint8_t buf[2048];
    usleep(2000);  // loopback delivery is synchronous, this is slack for a loaded machine
    return recv(rx, buf, sizeof(buf), MSG_DONTWAIT) == static_cast<ssize_t>(d.size());
  }
};
}  // namespace

TEST(BusFilter, OnlyTheWantedChannelsReachTheSocket) {
  FilteredSocket s({"ENCODERS", "GYRO", "MOCAP"});
  ASSERT_GE(s.rx, 0);
  ASSERT_EQ(s.attached, 1);
  EXPECT_TRUE(s.passes(lcmShort("GYRO")));
  EXPECT_TRUE(s.passes(lcmShort("ENCODERS")));
  EXPECT_TRUE(s.passes(lcmShort("MOCAP", 1500)));
  // A message on a wanted channel with the smallest possible payload still passes (shortest names compared first).
  EXPECT_TRUE(s.passes(lcmShort("GYRO", 0)));
  EXPECT_FALSE(s.passes(lcmShort("CART_POSE_ODOM")));
  EXPECT_FALSE(s.passes(lcmShort("MARKERS_WORLD", 1500)));
  EXPECT_FALSE(s.passes(lcmShort("STATUS_ESTIMATOR")));
  EXPECT_FALSE(s.passes(lcmShort("GYR")));                   // a prefix of a wanted name
  EXPECT_FALSE(s.passes(lcmShort("GYRO_RAW")));              // a wanted name as a prefix
  EXPECT_FALSE(s.passes(lcmShort("MOCAP2", 0)));             // one byte longer, nothing after it
  EXPECT_FALSE(s.passes(lcmShort("GYRO", 32, 0x12345678)));  // not LCM
  // A fragment of a large message passes whatever it carries: its later fragments name no channel.
  EXPECT_TRUE(s.passes(lcmShort("MARKERS_WORLD", 64, 0x4c433033)));
}

TEST(BusFilter, TheDiagnosticSwitchAndBadNamesAttachNothing) {
  ASSERT_EQ(setenv("MOCART_BUS_NOFILTER", "1", 1), 0);
  {
    FilteredSocket s({"GYRO"});
    EXPECT_EQ(s.attached, 0);
    EXPECT_TRUE(s.passes(lcmShort("CART_POSE_ODOM")));
  }
  unsetenv("MOCART_BUS_NOFILTER");
  EXPECT_TRUE(lcmChannelFilter({}).empty());
  EXPECT_TRUE(lcmChannelFilter({"GYRO", ""}).empty());
  // 3 head instructions, a load and a jump per 4/2/1-byte piece of each name with its NUL, drop and accept:
  // "GYRO\0" is 4+1 (2 pieces), "ENCODERS\0" 4+4+1 (3), "MOCAP\0" 4+2 (2).
  EXPECT_EQ(lcmChannelFilter({"ENCODERS", "GYRO", "MOCAP"}).size(), 3u + 2u * (2 + 3 + 2) + 2u);
  // Too many names for the 8-bit jumps: no filter rather than a wrong one.
  std::vector<std::string> many;
  for (int i = 0; i < 40; ++i) many.push_back("CHANNEL_NUMBER_" + std::to_string(i));
  EXPECT_TRUE(lcmChannelFilter(many).empty());
}

TEST(CpuUsage, OneLineFormatAndShareOfOneCore) {
  const CpuUsage u{1234000, 567000, 100000000};
  EXPECT_NEAR(u.percentOfOneCore(), 1.801, 1e-9);
  EXPECT_EQ(formatCpuUsage(u), "cpu: user 1.234 s, sys 0.567 s, wall 100.000 s, 1.80 % of one core");
  EXPECT_EQ(CpuUsage{}.percentOfOneCore(), 0.0);
  const CpuUsage now = cpuUsage();
  EXPECT_GT(now.wall_us, 0);
  EXPECT_GE(now.user_us + now.sys_us, 0);
}
