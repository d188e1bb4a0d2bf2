#include "mocart/tools/upgrade.hpp"

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"

#include <mocart/markers_world_t.hpp>
#include <mocart/mocap_frame_t.hpp>

#include <array>
#include <stdexcept>

namespace mocart::tools::upgrade {

namespace {
/// One old marker channel and the writer of its successor.
struct Lane {
  const char* legacy;
  bool mocap;
  compact::MarkerChannelWriter writer;
  int64_t layout_seq = 0;
};
}  // namespace

Stats run(LogReader& in, LogWriter& out) {
  std::array<Lane, 3> lanes{
      {{channels::kMocap, true, compact::MarkerChannelWriter(channels::kMocap)},
       {channels::kMarkersWorld, false, compact::MarkerChannelWriter(channels::kMarkersWorld)},
       {channels::kMarkersWorldSmoothed, false, compact::MarkerChannelWriter(channels::kMarkersWorldSmoothed)}}};
  Stats s;
  LogEventView ev;
  mocap_frame_t mocap{};
  while (in.next(ev)) {
    ++s.events;
    Lane* lane = nullptr;
    for (Lane& l : lanes) lane = ev.channel == l.legacy ? &l : lane;
    const int64_t t = ev.timestamp_us;
    const auto write = [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
      if (ch == lane->writer.layout()) ++s.layouts[ch];
      out.write(t, ch, b);
    };
    bool done = false;
    if (lane && lane->mocap && decodeInto(ev.data, ev.size, mocap)) {
      lane->writer.writeMocap(fromLcm(mocap), mocap.device_utime, mocap.recv_utime, write);
      done = true;
    } else if (lane && !lane->mocap) {
      if (const auto m = decode<markers_world_t>(ev.data, ev.size)) {
        lane->writer.writeWorld(fromLcm(*m), m->seq, lane->layout_seq, write);
        done = true;
      }
    }
    if (done) {
      ++s.upgraded[lane->legacy];
      continue;
    }
    if (lane) ++s.undecodable[lane->legacy];
    out.write(t, ev.channel, ev.data, ev.size);
    ++s.copied;
  }
  for (const Lane& l : lanes) s.out_of_range += l.writer.outOfRange();
  if (!out.close()) throw std::runtime_error(out.lastError());
  s.damage = in.damageReport();
  return s;
}

}  // namespace mocart::tools::upgrade
