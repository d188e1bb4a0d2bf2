// The udpm receiver (mocart/udpm_receiver.hpp): LCM URLs, LCM's datagrams reassembled into messages, and, in a
// private network namespace (ctest integration.udpm_receiver), messages that liblcm publishes received byte for
// byte beside liblcm's own subscriber.
#include "mocart/process.hpp"
#include "mocart/udpm_receiver.hpp"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <arpa/inet.h>
#include <cstdlib>
#include <string>
#include <vector>

using namespace mocart;

namespace {
using Bytes = std::vector<uint8_t>;

void put32(Bytes& b, uint32_t v) {
  for (int i = 3; i >= 0; --i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put16(Bytes& b, uint16_t v) {
  b.push_back(static_cast<uint8_t>(v >> 8));
  b.push_back(static_cast<uint8_t>(v));
}
Bytes payload(size_t n, uint8_t seed) {
  Bytes p(n);
  for (size_t i = 0; i < n; ++i) p[i] = static_cast<uint8_t>(seed + i * 7 + (i >> 9));
  return p;
}
Bytes shortMessage(const std::string& channel, const Bytes& data, uint32_t seqno = 1) {
  Bytes d;
  put32(d, 0x4c433032);
  put32(d, seqno);
  d.insert(d.end(), channel.begin(), channel.end());
  d.push_back(0);
  d.insert(d.end(), data.begin(), data.end());
  return d;
}
/// A large message cut as LCM cuts it (lcm_udpm.c): fragments of at most `frag` bytes after the 20-byte header, the
/// first starting with the channel and its NUL; offsets count the data only.
std::vector<Bytes> fragments(const std::string& channel, const Bytes& data, uint32_t seqno, size_t frag = 65423) {
  const size_t total = channel.size() + 1 + data.size();
  const size_t n = total / frag + (total % frag ? 1 : 0);
  std::vector<Bytes> out;
  size_t offset = 0;
  for (size_t no = 0; no < n; ++no) {
    Bytes d;
    put32(d, 0x4c433033);
    put32(d, seqno);
    put32(d, static_cast<uint32_t>(data.size()));
    put32(d, static_cast<uint32_t>(offset));
    put16(d, static_cast<uint16_t>(no));
    put16(d, static_cast<uint16_t>(n));
    size_t len = frag;
    if (no == 0) {
      d.insert(d.end(), channel.begin(), channel.end());
      d.push_back(0);
      len -= channel.size() + 1;
    }
    len = std::min(len, data.size() - offset);
    d.insert(d.end(), data.begin() + static_cast<std::ptrdiff_t>(offset),
             data.begin() + static_cast<std::ptrdiff_t>(offset + len));
    offset += len;
    out.push_back(std::move(d));
  }
  return out;
}

struct Got {
  std::string channel;
  Bytes data;
  int64_t utime;
};
struct Collect {
  std::vector<Got> got;
  BusSink sink() {
    return [this](const BusMessage& m) {
      got.push_back({std::string(m.channel), Bytes(m.data, m.data + m.size), m.recv_utime});
    };
  }
};
void add(LcmAssembler& a, uint64_t sender, const Bytes& d, int64_t t, Collect& c) {
  a.add(sender, d.data(), d.size(), t, c.sink());
}
}  // namespace

TEST(UdpmUrl, ReadsGroupPortAndReceiveBuffer) {
  const char* saved = std::getenv("LCM_DEFAULT_URL");
  const std::string keep = saved ? saved : "";
  unsetenv("LCM_DEFAULT_URL");
  const auto def = udpmAddress("");
  ASSERT_TRUE(def.has_value());
  EXPECT_EQ(def->text, "239.255.76.67:7667");
  EXPECT_EQ(def->group, inet_addr("239.255.76.67"));
  EXPECT_EQ(def->recv_buf_size, 0);
  setenv("LCM_DEFAULT_URL", "udpm://239.255.76.68:7668?ttl=0&recv_buf_size=4194304", 1);
  const auto env = udpmAddress("");
  ASSERT_TRUE(env.has_value());
  EXPECT_EQ(env->port, 7668);
  EXPECT_EQ(env->recv_buf_size, 4194304);
  if (saved)
    setenv("LCM_DEFAULT_URL", keep.c_str(), 1);
  else
    unsetenv("LCM_DEFAULT_URL");

  const auto u = udpmAddress("udpm://239.1.2.3:9000?recv_buf_size=65536&ttl=1");
  ASSERT_TRUE(u.has_value());
  EXPECT_EQ(u->text, "239.1.2.3:9000");
  EXPECT_EQ(u->port, 9000);
  EXPECT_EQ(u->recv_buf_size, 65536);
  EXPECT_EQ(udpmAddress("udpm://239.1.2.3")->port, 7667);
  EXPECT_EQ(udpmAddress("udpm://")->text, "239.255.76.67:7667");
  // Other providers: LCM's own receive path.
  EXPECT_FALSE(udpmAddress("memq://").has_value());
  EXPECT_FALSE(udpmAddress("file:///tmp/x.log?mode=r").has_value());
  EXPECT_FALSE(udpmAddress("udp://127.0.0.1:7667").has_value());
  // A udpm URL LCM would refuse is a clear error.
  EXPECT_THROW(udpmAddress("udpm://10.0.0.1:7667"), InputError);  // not a multicast group
  EXPECT_THROW(udpmAddress("udpm://239.1.2.3:99999"), InputError);
  EXPECT_THROW(udpmAddress("udpm://239.1.2.3:76x"), InputError);
  EXPECT_THROW(udpmAddress("udpm://239.1.2.3:7667?recv_buf_size=big"), InputError);
}

TEST(LcmAssembler, ShortMessagesAndWhatIsNotLcm) {
  LcmAssembler a;
  Collect c;
  const Bytes p = payload(100, 3);
  add(a, 1, shortMessage("ENCODERS", p), 111, c);
  add(a, 1, shortMessage("GYRO", {}), 112, c);  // an empty payload is a message
  ASSERT_EQ(c.got.size(), 2u);
  EXPECT_EQ(c.got[0].channel, "ENCODERS");
  EXPECT_EQ(c.got[0].data, p);
  EXPECT_EQ(c.got[0].utime, 111);
  EXPECT_TRUE(c.got[1].data.empty());
  // Each of these is counted and skipped.
  add(a, 1, Bytes{0x4c, 0x43, 0x30}, 1, c);  // shorter than a header
  Bytes bad_magic = shortMessage("GYRO", p);
  bad_magic[3] = '9';
  add(a, 1, bad_magic, 1, c);
  Bytes no_nul = shortMessage("GYRO", {});
  no_nul.pop_back();
  add(a, 1, no_nul, 1, c);                                 // the channel runs to the end
  add(a, 1, shortMessage(std::string(64, 'C'), p), 1, c);  // longer than LCM's 63
  add(a, 1, shortMessage("", p), 1, c);                    // no channel
  EXPECT_EQ(c.got.size(), 2u);
  EXPECT_EQ(a.malformed(), 5);
  EXPECT_EQ(a.datagrams(), 7);
  EXPECT_EQ(a.messages(), 2);
  add(a, 1, shortMessage(std::string(63, 'C'), p), 1, c);  // exactly 63 is LCM's limit, accepted
  EXPECT_EQ(c.got.size(), 3u);
}

TEST(LcmAssembler, LargeMessagesFromFragmentsInAnyOrder) {
  const Bytes big = payload(150000, 9);  // three fragments at LCM's fragment size
  const auto f = fragments("MARKERS_WORLD", big, 42);
  ASSERT_EQ(f.size(), 3u);
  {
    LcmAssembler a;
    Collect c;
    for (size_t i = 0; i < f.size(); ++i) add(a, 7, f[i], 1000 + static_cast<int64_t>(i), c);
    ASSERT_EQ(c.got.size(), 1u);
    EXPECT_EQ(c.got[0].channel, "MARKERS_WORLD");
    EXPECT_EQ(c.got[0].data, big);
    EXPECT_EQ(c.got[0].utime, 1002);  // the last fragment's stamp, as LCM gives it
    EXPECT_EQ(a.open(), 0u);
  }
  {
    LcmAssembler a;
    Collect c;
    add(a, 7, f[2], 5, c);
    add(a, 7, f[0], 3, c);
    EXPECT_EQ(a.open(), 1u);
    add(a, 7, f[1], 4, c);
    ASSERT_EQ(c.got.size(), 1u);
    EXPECT_EQ(c.got[0].data, big);
    EXPECT_EQ(c.got[0].utime, 5);
  }
  {
    // Two senders interleaved: each is reassembled from its own fragments.
    LcmAssembler a;
    Collect c;
    const Bytes other = payload(70000, 1);
    const auto g = fragments("SCENE", other, 42);  // the same sequence number, another socket
    add(a, 7, f[0], 1, c);
    add(a, 8, g[0], 1, c);
    add(a, 7, f[1], 1, c);
    add(a, 8, g[1], 1, c);
    add(a, 7, f[2], 1, c);
    ASSERT_EQ(c.got.size(), 2u);
    EXPECT_EQ(c.got[0].channel, "SCENE");
    EXPECT_EQ(c.got[0].data, other);
    EXPECT_EQ(c.got[1].data, big);
  }
}

TEST(LcmAssembler, AMissingFragmentLosesThatMessageOnlyAndIsCounted) {
  const Bytes big = payload(150000, 9);
  const auto f1 = fragments("MARKERS_WORLD", big, 1), f2 = fragments("MARKERS_WORLD", big, 2);
  LcmAssembler a;
  Collect c;
  add(a, 7, f1[0], 1, c);
  add(a, 7, f1[2], 1, c);  // f1[1] never comes
  for (const auto& d : f2) add(a, 7, d, 2, c);
  ASSERT_EQ(c.got.size(), 1u);
  EXPECT_EQ(c.got[0].utime, 2);
  EXPECT_EQ(a.incomplete(), 1);
  // A repeated fragment, one outside its message, one numbered past the count: counted, the message still whole.
  const auto f3 = fragments("MARKERS_WORLD", big, 3);
  add(a, 7, f3[0], 3, c);
  add(a, 7, f3[0], 3, c);
  Bytes past = f3[1];
  past[12] = 0x7f;  // offset far past the message's size
  add(a, 7, past, 3, c);
  Bytes numbered = f3[1];
  numbered[17] = 9;  // fragment 9 of 3
  add(a, 7, numbered, 3, c);
  EXPECT_EQ(a.malformed(), 3);
  add(a, 7, f3[1], 3, c);
  add(a, 7, f3[2], 3, c);
  ASSERT_EQ(c.got.size(), 2u);
  EXPECT_EQ(c.got[1].data, big);
  // More senders in reassembly than kept at once: the oldest is given up, counted.
  LcmAssembler b;
  for (uint64_t s = 0; s <= LcmAssembler::kMaxOpen; ++s) add(b, 100 + s, f1[0], 1, c);
  EXPECT_EQ(b.open(), LcmAssembler::kMaxOpen);
  EXPECT_EQ(b.incomplete(), 1);
  // And more bytes than kept (16 MiB): a second 10 MB message in reassembly gives up the first.
  LcmAssembler huge;
  const Bytes ten(10u << 20, 1);
  const auto t1 = fragments("SCENE", ten, 1), t2 = fragments("SCENE", ten, 2);
  add(huge, 1, t1[0], 1, c);
  add(huge, 2, t2[0], 1, c);
  EXPECT_EQ(huge.open(), 1u);
  EXPECT_EQ(huge.incomplete(), 1);
  for (size_t i = 1; i < t2.size(); ++i) add(huge, 2, t2[i], 2, c);
  EXPECT_EQ(c.got.back().data.size(), ten.size());
}

// ---- On a real bus, in a private network namespace (ctest integration.udpm_receiver runs these there).

namespace {
bool inNetns() {
  const char* v = std::getenv("MOCART_IN_NETNS");
  return v && std::string(v) == "1";
}
/// Reads until `want` messages came or 2 s passed.
std::vector<Got> receive(UdpmReceiver& r, size_t want) {
  Collect c;
  const int64_t until = nowUtime() + 2000000;
  while (c.got.size() < want && nowUtime() < until) {
    if (r.wait(50)) r.drain(c.sink());
  }
  return c.got;
}
}  // namespace

TEST(UdpmBus, ReceivesWhatLiblcmPublishesBesideLiblcmsOwnSubscriber) {
  if (!inNetns()) GTEST_SKIP() << "needs the private network namespace of ctest integration.udpm_receiver";
  const auto addr = udpmAddress("");
  ASSERT_TRUE(addr.has_value());
  // liblcm's subscriber first: its first subscription publishes LCM's self test on the bus.
  lcm::LCM sub("");
  int lcm_got = 0;
  struct H {
    int* n;
    void on(const lcm::ReceiveBuffer*, const std::string&) { ++*n; }
  } h{&lcm_got};
  sub.subscribe("GYRO|MARKERS_WORLD", &H::on, &h);
  UdpmReceiver all(*addr);
  UdpmReceiver gyro_only(*addr, {"GYRO"});
  EXPECT_TRUE(gyro_only.filtered());
  EXPECT_FALSE(all.filtered());
  lcm::LCM pub("");
  ASSERT_TRUE(pub.good());
  const Bytes small = payload(40, 5), big = payload(300000, 11);  // liblcm sends the big one in 5 fragments
  const int64_t before = nowUtime();
  ASSERT_EQ(pub.publish("GYRO", small.data(), static_cast<unsigned>(small.size())), 0);
  ASSERT_EQ(pub.publish("MARKERS_WORLD", big.data(), static_cast<unsigned>(big.size())), 0);
  ASSERT_EQ(pub.publish("GYRO", small.data(), static_cast<unsigned>(small.size())), 0);
  const int64_t after = nowUtime();
  const auto got = receive(all, 3);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].channel, "GYRO");
  EXPECT_EQ(got[0].data, small);
  EXPECT_EQ(got[1].channel, "MARKERS_WORLD");
  EXPECT_EQ(got[1].data, big);
  EXPECT_EQ(got[2].data, small);
  for (const auto& g : got) {
    // The kernel's arrival stamps, between the first publish and the return of the last.
    EXPECT_GE(g.utime, before - 1000);
    EXPECT_LE(g.utime, after + 1000);
  }
  EXPECT_EQ(all.assembler().incomplete(), 0);
  EXPECT_EQ(all.assembler().malformed(), 0);
  // The filtered socket got only the gyro (the big message's fragments pass the filter, LCM's design, and are
  // reassembled: the receiver's caller picks its channels).
  const auto g2 = receive(gyro_only, 3);
  int gyros = 0;
  for (const auto& g : g2) gyros += g.channel == "GYRO" ? 1 : 0;
  EXPECT_EQ(gyros, 2);
  // liblcm's own subscriber on the same port still gets every message: the sockets share the bus.
  const int64_t until = nowUtime() + 2000000;
  while (lcm_got < 3 && nowUtime() < until) sub.handleTimeout(50);
  EXPECT_EQ(lcm_got, 3);
}
