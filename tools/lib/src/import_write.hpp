// The one way mocart-import writes a converted session (the LCM-log and ROS-bag importers): SESSION_INFO at the first
// event, the events in the order given, SESSION_INFO again at the last event (mocart-eval takes the last one), every
// message counted per channel. Out: any event type with log_us, channel and bytes. And the one way they say which
// inputs the estimator waits for in the session file they write (estimator.inputs).
#pragma once

#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"

#include <mocart/session_info_t.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace mocart::tools::import_detail {

/// Nothing is written for no events. info's start_utime and utime become the first event's time.
template <class Out>
void writeSession(LogWriter& writer, session_info_t info, const std::vector<Out>& out,
                  std::map<std::string, int64_t>& written) {
  if (out.empty()) return;
  info.start_utime = out.front().log_us;
  info.utime = info.start_utime;
  const auto info_bytes = encode(info);
  writer.write(out.front().log_us, channels::kSessionInfo, info_bytes);
  for (const auto& o : out) {
    writer.write(o.log_us, o.channel, o.bytes);
    ++written[o.channel];
  }
  writer.write(out.back().log_us, channels::kSessionInfo, info_bytes);
  written[channels::kSessionInfo] = 2;
}

/// cfg's estimator.inputs set to these input names (core/registry.hpp).
inline void setInputs(SessionConfig& cfg, const std::vector<std::string>& names) {
  cfg.estimator.expected.fill(false);
  for (const auto& n : names) cfg.estimator.expected[static_cast<int>(inputByName(n)->stream)] = true;
}

}  // namespace mocart::tools::import_detail
