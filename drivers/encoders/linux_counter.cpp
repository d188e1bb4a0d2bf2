#include "linux_counter.hpp"

#include <cstdlib>
#include <cstring>

namespace mocart::drivers {

namespace {
uint64_t hostU64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);  // the kernel writes whole records in host byte order
  return v;
}
void putHostU64(uint8_t* p, uint64_t v) { std::memcpy(p, &v, 8); }
}  // namespace

void CounterEventParser::feed(const uint8_t* data, size_t n, std::vector<CounterEvent>& out) {
  buf_.insert(buf_.end(), data, data + n);
  size_t pos = 0;
  while (buf_.size() - pos >= kRecord) {
    const uint8_t* r = &buf_[pos];
    CounterEvent e;
    e.timestamp_ns = hostU64(r + CounterEventLayout::kTimestamp);
    e.value = hostU64(r + CounterEventLayout::kValue);
    e.component_type = r[CounterEventLayout::kComponentType];
    e.scope = r[CounterEventLayout::kComponentScope];
    e.parent = r[CounterEventLayout::kComponentParent];
    e.id = r[CounterEventLayout::kComponentId];
    e.event = r[CounterEventLayout::kEvent];
    e.channel = r[CounterEventLayout::kChannel];
    e.status = r[CounterEventLayout::kStatus];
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
  std::vector<uint8_t> b(CounterEventParser::kRecord, 0);
  putHostU64(&b[CounterEventLayout::kTimestamp], e.timestamp_ns);
  putHostU64(&b[CounterEventLayout::kValue], e.value);
  b[CounterEventLayout::kComponentType] = e.component_type;
  b[CounterEventLayout::kComponentScope] = e.scope;
  b[CounterEventLayout::kComponentParent] = e.parent;
  b[CounterEventLayout::kComponentId] = e.id;
  b[CounterEventLayout::kEvent] = e.event;
  b[CounterEventLayout::kChannel] = e.channel;
  b[CounterEventLayout::kStatus] = e.status;
  return b;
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
