// Qualisys QTM RT protocol: packet splitting, data packets, the 3D parameters XML, on arbitrary bytes in chunks.
#include "fuzz_input.hpp"
#include "qtm_protocol.hpp"

using namespace mocart::drivers;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  QtmPacketReader r;
  std::vector<QtmPacket> packets;
  size_t total = 0;
  mocart::fuzz::chunked(data + 1, size - 1, data[0] % 64, [&](const uint8_t* b, size_t n) {
    const size_t before = packets.size();
    r.feed(b, n, packets);
    for (size_t i = before; i < packets.size(); ++i) {
      FUZZ_CHECK(packets[i].bytes_after < n);
      total += packets[i].payload.size() + 8;
    }
  });
  FUZZ_CHECK(total <= size - 1);
  for (const QtmPacket& p : packets) {
    QtmFrame f;
    if (parseQtmData(p.payload, f)) {
      FUZZ_CHECK(f.markers.size() * 12 <= p.payload.size());
      FUZZ_CHECK(!f.markers.empty() <= f.has_markers);
    }
    const auto labels = parseQtm3dLabels(p.text());
    size_t chars = 0;
    for (const auto& l : labels) chars += l.size();
    FUZZ_CHECK(chars <= p.payload.size());
  }
  // The whole input as one data payload and as XML too (the packet framing above rarely lets a big one through).
  QtmFrame f;
  const std::vector<uint8_t> all(data + 1, data + size);
  if (parseQtmData(all, f)) FUZZ_CHECK(f.markers.size() * 12 <= all.size());
  parseQtm3dLabels(std::string(all.begin(), all.end()));
  return 0;
}
