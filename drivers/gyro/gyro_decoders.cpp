#include "gyro_decoders.hpp"

#include "mocart/core/geometry.hpp"

#include <cmath>
#include <stdexcept>

namespace mocart::drivers {

int defaultGyroBaud(const GyroDeviceConfig& c) {
  if (c.baud > 0) return c.baud;
  return c.protocol == "dsp3000" ? 38400 : 921600;
}

namespace {
StampedGyro gyroSample(int64_t device, int64_t recv, double rate, double delta, double dt, bool valid, double temp) {
  StampedGyro s;
  s.sample.yaw_rate_radps = rate;
  s.sample.delta_angle_rad = delta;
  s.sample.dt_s = dt;
  s.sample.valid = valid;
  s.sample.temperature_c = temp;
  s.device_utime = device;
  s.recv_utime = recv;
  return s;
}
ClockMapOptions clockOptions(const GyroDeviceConfig& c) {
  ClockMapOptions o;
  o.max_drift = c.max_clock_drift;
  return o;
}
int64_t us(double v) { return static_cast<int64_t>(std::llround(v)); }
}  // namespace

GyroBatchDecoder::GyroBatchDecoder(const GyroDeviceConfig& c) : stamper_(clockOptions(c)) {}

void GyroBatchDecoder::add(StampedGyro s, int64_t t_sent) {
  stamper_.add(s.device_utime, t_sent);
  batch_.push_back(std::move(s));
}

void GyroBatchDecoder::emit(std::vector<Outgoing>& out) {
  stamper_.finish(stamps_);
  for (size_t i = 0; i < batch_.size(); ++i) {
    batch_[i].sample.time_us = stamps_[i];
    batch_[i].sample.seq = seq_++;
    out.push_back(outgoing(batch_[i]));
  }
  batch_.clear();
}

void GyroBatchDecoder::appendCounters(Counters& c) const {
  const auto& m = stamper_.map();
  c.insert(c.end(), {{"invalid_samples", invalid_},
                     {"clock_rejected", m.rejected()},
                     {"clock_resyncs", m.resyncs()},
                     {"stamps_held", stamper_.held()},
                     {"stamps_slewed", stamper_.slewing()},
                     {"stamps_stepped", stamper_.stepped()}});
}

KvhADecoder::KvhADecoder(const GyroDeviceConfig& c)
    : GyroBatchDecoder(c),
      axis_(c.axis == "x"   ? 0
            : c.axis == "y" ? 1
                            : 2),
      sign_(c.sign),
      scale_(c.units == "deg" ? kPi / 180.0 : 1.0),
      rate_hz_(c.rate_hz > 0 ? c.rate_hz : 1000.0),
      period_us_(1e6 / rate_hz_),
      byte_us_(10.0e6 / defaultGyroBaud(c)),
      delta_(c.output == "delta_angle") {}

void KvhADecoder::streamRestarted() {
  p_.reset();
  stamper_.reset();
  last_seq_ = -1;
}

void KvhADecoder::decode(const uint8_t* data, size_t n, int64_t recv, std::vector<Outgoing>& out) {
  frames_.clear();
  p_.feed(data, n, frames_);
  for (const KvhAFrame& f : frames_) {
    // The device clock: the 7-bit counter unwrapped. A step > 1 is frames lost on the way (they widen this
    // sample's interval in rate mode). The bytes consumed since the previous good frame tell how many 36-byte
    // slots passed on the wire, which resolves whole wraps (128 frames lost to garbage) the counter cannot show.
    int64_t steps = 1;
    if (last_seq_ < 0) {
      ticks_ = f.seq;
    } else {
      steps = (f.seq - last_seq_ + 128) & 127;
      if (steps == 0) steps = 128;
      const int64_t slots = us(static_cast<double>(f.wire_bytes) / KvhFormatAParser::kFrameSize);
      if (slots - steps >= 64) {
        const int64_t wraps = us(static_cast<double>(slots - steps) / 128.0);
        steps += 128 * wraps;
        wrap_gaps_ += 128 * wraps;
        ++wraps_found_;
      }
      ticks_ += steps;
    }
    last_seq_ = f.seq;
    const int64_t device_us = satFromDouble(std::round(static_cast<double>(ticks_) * period_us_));
    const double v = sign_ * scale_ * static_cast<double>(f.gyro[axis_]);
    const bool valid = f.gyroValid(axis_);
    if (!valid) ++invalid_;
    // Host upper bound of the sample instant: the frame's last byte arrived before the bytes after it in this read
    // were sent, and the sample was taken before its first byte went out.
    const int64_t t_end = recv - us(static_cast<double>(f.bytes_after) * byte_us_);
    const int64_t t_sent = t_end - us(KvhFormatAParser::kFrameSize * byte_us_);
    add(gyroSample(device_us, t_end, delta_ ? v * rate_hz_ : v, delta_ ? v : kNaN,
                   static_cast<double>(steps) / rate_hz_, valid, static_cast<double>(f.temperature_c)),
        t_sent);
  }
  emit(out);
}

Counters KvhADecoder::counters() const {
  const auto& c = p_.counters();
  Counters out = {{"frames", c.frames},
                  {"crc_errors", c.crc_errors},
                  {"skipped_bytes", c.skipped_bytes},
                  {"device_seq_gaps", c.seq_gaps + wrap_gaps_},
                  {"counter_wraps_from_bytes", wraps_found_}};
  appendCounters(out);
  return out;
}

Dsp3000Decoder::Dsp3000Decoder(const GyroDeviceConfig& c)
    : GyroBatchDecoder(c),
      mode_(c.dsp3000_mode == "incremental"  ? Dsp3000Mode::kIncremental
            : c.dsp3000_mode == "integrated" ? Dsp3000Mode::kIntegrated
                                             : Dsp3000Mode::kRate),
      sign_(c.sign),
      rate_hz_(c.rate_hz > 0 ? c.rate_hz : 100.0),
      period_us_(1e6 / rate_hz_),
      byte_us_(10.0e6 / defaultGyroBaud(c)) {}

void Dsp3000Decoder::streamRestarted() {
  p_.reset();
  stamper_.reset();
  have_ticks_ = false;
  have_prev_ = false;  // an integrated angle restarts with the connection (the mode command is sent again)
}

void Dsp3000Decoder::decode(const uint8_t* data, size_t n, int64_t recv, std::vector<Outgoing>& out) {
  lines_.clear();
  p_.feed(data, n, lines_);
  const double dt = 1.0 / rate_hz_;
  for (const Dsp3000Line& l : lines_) {
    // The device clock: the output slot index (a bad line still took its slot on the wire).
    ticks_ = have_ticks_ ? ticks_ + l.slots : 0;
    have_ticks_ = true;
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
      delta = first ? 0.0 : v - prev_integrated_rad_;
      prev_integrated_rad_ = v;
      have_prev_ = true;
      rate = delta / (dt * static_cast<double>(l.slots));  // lost lines widen the interval
      if (first) continue;
    }
    if (!l.valid) ++invalid_;
    const int64_t device_us = satFromDouble(std::round(static_cast<double>(ticks_) * period_us_));
    const int64_t t_end = recv - us(static_cast<double>(l.bytes_after) * byte_us_);
    // A line is ~20 characters; its value was sampled before the first one went out.
    const int64_t t_sent = t_end - us(20 * byte_us_);
    add(gyroSample(device_us, t_end, rate, delta,
                   mode_ == Dsp3000Mode::kIntegrated ? dt * static_cast<double>(l.slots) : dt, l.valid, kNaN),
        t_sent);
  }
  emit(out);
}

Counters Dsp3000Decoder::counters() const {
  const auto& c = p_.counters();
  Counters out = {{"lines", c.lines}, {"bad_lines", c.bad_lines}, {"skipped_bytes", c.skipped_bytes}};
  appendCounters(out);
  return out;
}

std::unique_ptr<ByteDecoder> makeGyroDecoder(const GyroDeviceConfig& c) {
  if (c.protocol == "kvh_format_a") return std::make_unique<KvhADecoder>(c);
  if (c.protocol == "dsp3000") return std::make_unique<Dsp3000Decoder>(c);
  throw std::invalid_argument("unknown gyro protocol '" + c.protocol + "'");
}

}  // namespace mocart::drivers
