#include "gyro_decoders.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/geometry.hpp"

#include <cmath>
#include <stdexcept>

namespace mocart::drivers {

int defaultGyroBaud(const GyroDeviceConfig& c) {
  if (c.baud > 0) return c.baud;
  return c.protocol == "dsp3000" ? 38400 : 921600;
}

namespace {
Outgoing gyroMessage(int64_t utime, int64_t seq, int64_t recv, double rate, double delta, double dt, bool valid,
                     double temp) {
  gyro_t m;
  m.utime = utime;
  m.seq = seq;
  m.device_utime = 0;
  m.recv_utime = recv;
  m.yaw_rate_radps = rate;
  m.delta_angle_rad = delta;
  m.dt_s = dt;
  m.valid = valid;
  m.temperature_c = static_cast<float>(temp);
  return {utime, channels::kGyro, encode(m)};
}
}  // namespace

KvhADecoder::KvhADecoder(const GyroDeviceConfig& c)
    : axis_(c.axis == "x" ? 0 : c.axis == "y" ? 1 : 2),
      sign_(c.sign),
      scale_(c.units == "deg" ? kPi / 180.0 : 1.0),
      rate_hz_(c.rate_hz > 0 ? c.rate_hz : 1000.0),
      byte_us_(10.0e6 / defaultGyroBaud(c)),
      delta_(c.output == "delta_angle") {}

void KvhADecoder::decode(const uint8_t* data, size_t n, int64_t recv, std::vector<Outgoing>& out) {
  frames_.clear();
  p_.feed(data, n, frames_);
  for (const KvhAFrame& f : frames_) {
    // Frames lost on the way (7-bit sequence) widen this sample's interval in rate mode.
    const int steps = last_seq_ < 0 ? 1 : std::max(1, (f.seq - last_seq_ + 128) & 127);
    last_seq_ = f.seq;
    const double dt = steps / rate_hz_;
    const double v = sign_ * scale_ * static_cast<double>(f.gyro[axis_]);
    const bool valid = f.gyroValid(axis_);
    if (!valid) ++invalid_;
    const double rate = delta_ ? v * rate_hz_ : v;
    const double delta = delta_ ? v : kNaN;
    const int64_t t_end = recv - static_cast<int64_t>(std::llround(static_cast<double>(f.bytes_after) * byte_us_));
    const int64_t utime = t_end - static_cast<int64_t>(std::llround(KvhFormatAParser::kFrameSize * byte_us_));
    out.push_back(gyroMessage(utime, seq_++, t_end, rate, delta, dt, valid, f.temperature_c));
  }
}

Counters KvhADecoder::counters() const {
  const auto& c = p_.counters();
  return {{"frames", c.frames}, {"crc_errors", c.crc_errors}, {"skipped_bytes", c.skipped_bytes},
          {"device_seq_gaps", c.seq_gaps}, {"invalid_samples", invalid_}};
}

Dsp3000Decoder::Dsp3000Decoder(const GyroDeviceConfig& c)
    : mode_(c.dsp3000_mode == "incremental"  ? Dsp3000Mode::kIncremental
            : c.dsp3000_mode == "integrated" ? Dsp3000Mode::kIntegrated
                                             : Dsp3000Mode::kRate),
      sign_(c.sign),
      rate_hz_(c.rate_hz > 0 ? c.rate_hz : 100.0),
      byte_us_(10.0e6 / defaultGyroBaud(c)) {}

void Dsp3000Decoder::decode(const uint8_t* data, size_t n, int64_t recv, std::vector<Outgoing>& out) {
  lines_.clear();
  p_.feed(data, n, lines_);
  const double dt = 1.0 / rate_hz_;
  for (const Dsp3000Line& l : lines_) {
    const double v = sign_ * deg2rad(l.value);
    double rate = 0, delta = kNaN;
    if (mode_ == Dsp3000Mode::kRate) {
      rate = v;
    } else if (mode_ == Dsp3000Mode::kIncremental) {
      delta = v;
      rate = v / dt;
    } else {
      // Integrated angle: the increment is the difference of successive readings.
      const bool first = !have_prev_;
      delta = first ? 0.0 : v - prev_integrated_deg_;
      prev_integrated_deg_ = v;
      have_prev_ = true;
      rate = delta / dt;
      if (first) continue;
    }
    if (!l.valid) ++invalid_;
    const int64_t t_end = recv - static_cast<int64_t>(std::llround(static_cast<double>(l.bytes_after) * byte_us_));
    // A line is ~20 characters; its value was sampled before the first one went out.
    const int64_t utime = t_end - static_cast<int64_t>(std::llround(20 * byte_us_));
    out.push_back(gyroMessage(utime, seq_++, t_end, rate, delta, dt, l.valid, kNaN));
  }
}

Counters Dsp3000Decoder::counters() const {
  const auto& c = p_.counters();
  return {{"lines", c.lines}, {"bad_lines", c.bad_lines}, {"skipped_bytes", c.skipped_bytes},
          {"invalid_samples", invalid_}};
}

std::unique_ptr<ByteDecoder> makeGyroDecoder(const GyroDeviceConfig& c) {
  if (c.protocol == "kvh_format_a") return std::make_unique<KvhADecoder>(c);
  if (c.protocol == "dsp3000") return std::make_unique<Dsp3000Decoder>(c);
  throw std::invalid_argument("unknown gyro protocol '" + c.protocol + "'");
}

}  // namespace mocart::drivers
