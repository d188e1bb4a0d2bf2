#include "linux_counter.hpp"

#include <linux/counter.h>
#include <cstdlib>
#include <cstring>

namespace mocart::drivers {

static_assert(sizeof(struct counter_event) == CounterEventParser::kRecord, "struct counter_event is 24 bytes");

void CounterEventParser::feed(const uint8_t* data, size_t n, std::vector<CounterEvent>& out) {
  buf_.insert(buf_.end(), data, data + n);
  size_t pos = 0;
  while (buf_.size() - pos >= kRecord) {
    struct counter_event raw;
    std::memcpy(&raw, &buf_[pos], kRecord);  // the kernel writes whole records in host byte order
    CounterEvent e;
    e.timestamp_ns = raw.timestamp;
    e.value = raw.value;
    e.component_type = raw.watch.component.type;
    e.scope = raw.watch.component.scope;
    e.parent = raw.watch.component.parent;
    e.id = raw.watch.component.id;
    e.event = raw.watch.event;
    e.channel = raw.watch.channel;
    e.status = raw.status;
    pos += kRecord;
    e.bytes_after = buf_.size() - pos;
    ++events_;
    if (e.status) {
      ++errors_;
      continue;
    }
    out.push_back(e);
  }
  buf_.erase(buf_.begin(), buf_.begin() + static_cast<long>(pos));
}

std::vector<uint8_t> encodeCounterEvent(const CounterEvent& e) {
  struct counter_event raw;
  std::memset(&raw, 0, sizeof raw);
  raw.timestamp = e.timestamp_ns;
  raw.value = e.value;
  raw.watch.component.type = e.component_type;
  raw.watch.component.scope = e.scope;
  raw.watch.component.parent = e.parent;
  raw.watch.component.id = e.id;
  raw.watch.event = e.event;
  raw.watch.channel = e.channel;
  raw.status = e.status;
  const auto* p = reinterpret_cast<const uint8_t*>(&raw);
  return std::vector<uint8_t>(p, p + sizeof raw);
}

void SysfsLineParser::feed(const uint8_t* data, size_t n, std::vector<SysfsCounts>& out) {
  for (size_t i = 0; i < n; ++i) {
    if (data[i] != '\n') {
      if (line_.size() < 64) line_.push_back(static_cast<char>(data[i]));
      continue;
    }
    char* end = nullptr;
    const char* p = line_.c_str();
    SysfsCounts c;
    c.left = std::strtoull(p, &end, 10);
    const bool ok1 = end != p;
    p = end;
    c.right = std::strtoull(p, &end, 10);
    if (ok1 && end != p && *end == '\0') {
      c.bytes_after = n - i - 1;
      out.push_back(c);
    } else {
      ++bad_;
    }
    line_.clear();
  }
}

}  // namespace mocart::drivers
