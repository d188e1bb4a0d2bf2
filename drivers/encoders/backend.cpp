// The encoder driver's device backends: the mocart microcontroller protocol over serial, or the Linux counter
// subsystem (sysfs count files polled at a fixed rate, or /dev/counterN events).
#include "encoder_decoders.hpp"

#include "mocart/channels.hpp"
#include "mocart/drivers/backend.hpp"
#include "mocart/drivers/reconnector.hpp"
#include "mocart/drivers/serial_port.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>

#include <fcntl.h>
#include <linux/counter.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cerrno>
#include <cstddef>
#include <cstring>

#include <fstream>

namespace mocart::drivers {

// The pure parser's record layout is the kernel's.
static_assert(sizeof(struct counter_event) == CounterEventParser::kRecord, "struct counter_event is 24 bytes");
static_assert(offsetof(counter_event, timestamp) == CounterEventLayout::kTimestamp);
static_assert(offsetof(counter_event, value) == CounterEventLayout::kValue);
static_assert(offsetof(counter_event, watch.component.type) == CounterEventLayout::kComponentType);
static_assert(offsetof(counter_event, watch.component.scope) == CounterEventLayout::kComponentScope);
static_assert(offsetof(counter_event, watch.component.parent) == CounterEventLayout::kComponentParent);
static_assert(offsetof(counter_event, watch.component.id) == CounterEventLayout::kComponentId);
static_assert(offsetof(counter_event, watch.event) == CounterEventLayout::kEvent);
static_assert(offsetof(counter_event, watch.channel) == CounterEventLayout::kChannel);
static_assert(offsetof(counter_event, status) == CounterEventLayout::kStatus);

namespace {

/// Polls two sysfs count files; each poll yields the text "<left> <right>\n". Count files that cannot be read are a
/// device that is not there: the poll backs off (Reconnector) until they can be read again.
class SysfsPollSource : public ByteSource {
 public:
  SysfsPollSource(std::string left, std::string right, double hz)
      : left_(std::move(left)),
        right_(std::move(right)),
        period_us_(static_cast<int64_t>(1e6 / hz)),
        link_(BackoffPolicy{100000, 2000000, 2.0}) {}
  long read(uint8_t* buf, size_t n, int timeout_ms, int64_t* recv) override {
    const int64_t now = nowUtime();
    if (!link_.isConnected() && !link_.due()) {
      sleepUntil(std::min(link_.nextAttemptUtime(), now + static_cast<int64_t>(timeout_ms) * 1000));
      return 0;
    }
    if (next_ == 0) next_ = now;
    if (now < next_) {
      sleepUntil(std::min(next_, now + static_cast<int64_t>(timeout_ms) * 1000));
      return 0;
    }
    next_ += period_us_;
    if (next_ < now) next_ = now + period_us_;  // fell behind: skip, do not burst
    std::string l, r, why;
    if (!readCount(left_, l, &why) || !readCount(right_, r, &why)) {
      ++read_errors_;
      if (link_.isConnected()) {
        link_.lost(why);
      } else {
        link_.attemptFailed(why);
      }
      return 0;
    }
    if (!link_.isConnected()) link_.connected();
    const std::string line = l + " " + r + "\n";
    if (line.size() > n) return 0;
    std::memcpy(buf, line.data(), line.size());
    *recv = nowUtime();
    return static_cast<long>(line.size());
  }
  std::string state() const override { return link_.statusState(); }
  Counters counters() const override { return {{"read_errors", read_errors_}, {"reconnects", link_.reconnects()}}; }
  std::string describe() const override { return left_ + " + " + right_ + " linux_counter"; }

 private:
  static bool readCount(const std::string& path, std::string& out, std::string* why) {
    std::ifstream f(path);
    if (!f) {
      *why = path + ": " + std::strerror(errno);
      return false;
    }
    if (!(f >> out) || out.empty() || out.find_first_not_of("0123456789") != std::string::npos) {
      *why = path + ": not a count";
      return false;
    }
    return true;
  }
  std::string left_, right_;
  int64_t period_us_, next_ = 0, read_errors_ = 0;
  Reconnector link_;
};

/// Reads struct counter_event records from /dev/counterN (watches set up with ioctl) or from any other file
/// or pipe that carries such records (tests, replays). Reopened with backoff (Reconnector) when it goes away.
class CounterEventSource : public ByteSource {
 public:
  CounterEventSource(std::string path, int left, int right)
      : path_(std::move(path)), left_(left), right_(right), link_(BackoffPolicy{100000, 2000000, 2.0}) {}
  ~CounterEventSource() override {
    if (fd_ >= 0) ::close(fd_);
  }
  long read(uint8_t* buf, size_t n, int timeout_ms, int64_t* recv) override {
    if (fd_ < 0 && !connectWhenDue(link_, timeout_ms, [&](std::string* why) { return open(why); })) return 0;
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return 0;
    const ssize_t got = ::read(fd_, buf, n);
    *recv = nowUtime();
    if (got > 0) return static_cast<long>(got);
    if (got < 0 && (errno == EAGAIN || errno == EINTR)) return 0;
    const std::string why = path_ + ": " + (got == 0 ? std::string("the writer went away") : std::strerror(errno));
    ::close(fd_);  // writer gone or device removed: reopen
    fd_ = -1;
    link_.lost(why);
    spdlog::warn("{}", why);
    return 0;
  }
  std::string state() const override { return link_.statusState(); }
  Counters counters() const override {
    return {
        {"reconnects", link_.reconnects()}, {"open_failures", link_.failures()}, {"watch_failures", watch_failures_}};
  }
  std::string describe() const override { return path_ + " linux_counter events"; }
  /// Every reopening is a new stream: the decoder restarts its clock map.
  int64_t generation() const override { return link_.reconnects(); }

 private:
  bool open(std::string* why) {
    fd_ = ::open(path_.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
      *why = path_ + ": " + std::strerror(errno);
      return false;
    }
    struct stat st {};
    fstat(fd_, &st);
    if (S_ISCHR(st.st_mode)) {
      // Watch both counts on the same (change-of-state) event so each event latches them together.
      for (int id : {left_, right_}) {
        counter_watch w{};
        w.component.type = COUNTER_COMPONENT_COUNT;
        w.component.scope = COUNTER_SCOPE_COUNT;
        w.component.parent = static_cast<uint8_t>(id);
        w.event = COUNTER_EVENT_CHANGE_OF_STATE;
        if (ioctl(fd_, COUNTER_ADD_WATCH_IOCTL, &w) != 0) {
          ++watch_failures_;
          spdlog::warn("{}: cannot watch count{}: {}", path_, id, std::strerror(errno));
        }
      }
      ioctl(fd_, COUNTER_ENABLE_EVENTS_IOCTL);
    }
    return true;
  }
  std::string path_;
  int left_, right_, fd_ = -1;
  int64_t watch_failures_ = 0;
  Reconnector link_;
};

}  // namespace

Backend makeBackend(const SessionConfig& cfg, const DeviceOverrides& o) {
  EncoderDeviceConfig e = cfg.drivers.encoders;
  if (!o.device.empty()) (e.source == "serial" ? e.device : e.chardev) = o.device;
  if (o.baud) e.baud = o.baud;
  if (o.raw) e.raw_capture = true;
  const std::string file = cfg.source_file.empty() ? "(command line)" : cfg.source_file;
  Backend b;
  if (e.source == "serial") {
    if (!isSupportedBaud(e.baud)) {
      throw ConfigError(file, "drivers.encoders.baud", "unsupported baud " + std::to_string(e.baud));
    }
    b.decoder = makeEncoderDecoder(e);
    b.source = makeSerialSource(e.device, e.baud, "mocart_encoder_protocol");
  } else {
    const int l = countIndex(e.left_count), r = countIndex(e.right_count);
    if (l < 0) throw ConfigError(file, "drivers.encoders.left_count", "expected countN, got '" + e.left_count + "'");
    if (r < 0) throw ConfigError(file, "drivers.encoders.right_count", "expected countN, got '" + e.right_count + "'");
    if (!e.chardev.empty()) {
      b.decoder = makeEncoderDecoder(e);
      b.source = std::make_unique<CounterEventSource>(e.chardev, l, r);
    } else {
      b.decoder = makeEncoderDecoder(e);
      b.source = std::make_unique<SysfsPollSource>(e.counter_dir + "/" + e.left_count + "/count",
                                                   e.counter_dir + "/" + e.right_count + "/count", e.poll_hz);
    }
  }
  if (e.raw_capture) b.raw_channel = channels::kRawEncoders;
  return b;
}

}  // namespace mocart::drivers
