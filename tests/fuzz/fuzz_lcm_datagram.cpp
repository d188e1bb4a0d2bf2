// mocart::LcmAssembler (the udpm receiver's reassembly, mocart/udpm_receiver.hpp) on arbitrary datagrams. The input
// is a sequence of records: [sender, 1 byte][length, 2 bytes big-endian][that many bytes]. Every datagram is counted
// once; every message given out has a channel of 1-63 bytes without a NUL and a size within LCM's limit; no more
// messages are in reassembly than the assembler keeps. Nothing may read out of bounds or allocate more than
// LCM's 256 MiB limit per message.
#include "fuzz_input.hpp"
#include "mocart/udpm_receiver.hpp"

using namespace mocart;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  LcmAssembler a;
  int64_t given = 0, fed = 0;
  const BusSink sink = [&](const BusMessage& m) {
    FUZZ_CHECK(!m.channel.empty() && m.channel.size() <= LcmAssembler::kMaxChannel);
    FUZZ_CHECK(m.channel.find('\0') == std::string_view::npos);
    FUZZ_CHECK(m.size <= LcmAssembler::kMaxMessage);
    FUZZ_CHECK(m.size == 0 || m.data != nullptr);
    volatile uint8_t sum = 0;
    for (size_t i = 0; i < m.size; i += 4096) sum = static_cast<uint8_t>(sum + m.data[i]);  // readable
    if (m.size > 0) sum = static_cast<uint8_t>(sum + m.data[m.size - 1]);
    ++given;
  };
  size_t at = 0;
  while (at + 3 <= size) {
    const uint64_t sender = data[at];
    const size_t n = std::min<size_t>((size_t{data[at + 1]} << 8) | data[at + 2], size - at - 3);
    // A copy of exactly the datagram's bytes: the sanitizer sees any read past its end.
    std::vector<uint8_t> d(data + at + 3, data + at + 3 + n);
    a.add(sender, d.data(), d.size(), static_cast<int64_t>(at), sink);
    ++fed;
    at += 3 + n;
    FUZZ_CHECK(a.open() <= LcmAssembler::kMaxOpen);
  }
  FUZZ_CHECK(a.datagrams() == fed);
  FUZZ_CHECK(a.messages() == given);
  FUZZ_CHECK(a.messages() + a.malformed() <= a.datagrams());
  return 0;
}
