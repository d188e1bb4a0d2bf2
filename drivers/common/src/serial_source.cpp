#include "mocart/drivers/backend.hpp"
#include "mocart/drivers/serial_port.hpp"

namespace mocart::drivers {

namespace {
class SerialSource : public ByteSource {
 public:
  SerialSource(SerialSettings s, std::string protocol, std::function<void(SerialPort&)> on_open)
      : t_(std::move(s)), what_(t_.settings().device + " " + protocol) {
    t_.on_open = std::move(on_open);
  }
  long read(uint8_t* buf, size_t n, int timeout_ms, int64_t* recv) override {
    return static_cast<long>(t_.read(buf, n, timeout_ms, recv));
  }
  std::string state() const override { return t_.link().statusState(); }
  Counters counters() const override {
    return {{"reconnects", t_.link().reconnects()}, {"open_failures", t_.link().failures()}};
  }
  std::string describe() const override { return what_; }
  /// Every reopening is a new stream: the decoder drops partial frames and restarts its clock map.
  int64_t generation() const override { return t_.link().reconnects(); }

 private:
  SerialTransport t_;
  std::string what_;
};
}  // namespace

std::unique_ptr<ByteSource> makeSerialSource(const std::string& device, int baud, const std::string& protocol,
                                             std::function<void(SerialPort&)> on_open) {
  return std::make_unique<SerialSource>(SerialSettings{device, baud}, protocol, std::move(on_open));
}

}  // namespace mocart::drivers
