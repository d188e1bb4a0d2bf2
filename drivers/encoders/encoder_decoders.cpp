#include "encoder_decoders.hpp"

#include <cmath>

namespace mocart::drivers {

// The board's flags go into the message unchanged: its bits are the message's.
static_assert(McuParser::kFlagLeftFault == EncoderSample::kFlagLeftFault &&
                  McuParser::kFlagRightFault == EncoderSample::kFlagRightFault &&
                  McuParser::kFlagReset == EncoderSample::kFlagDeviceReset,
              "the MCU protocol's flags are encoders_t's");

int countIndex(const std::string& name) {
  if (name.rfind("count", 0) != 0 || name.size() == 5) return -1;
  try {
    return std::stoi(name.substr(5));
  } catch (const std::exception&) {
    return -1;
  }
}

std::unique_ptr<ByteDecoder> makeEncoderDecoder(const EncoderDeviceConfig& c) {
  if (c.source == "serial") return std::make_unique<McuDecoder>(c);
  if (!c.chardev.empty()) return std::make_unique<CounterEventDecoder>(c);
  return std::make_unique<SysfsDecoder>(c);
}

Outgoing EncoderMessageBuilder::make(int64_t utime, int64_t device_utime, int64_t recv_utime, uint32_t left,
                                     uint32_t right, int32_t flags) {
  last_l_ = base_l_ + ul_.update(left);
  last_r_ = base_r_ + ur_.update(right);
  StampedEncoders s;
  s.sample.time_us = utime;
  s.sample.seq = seq_++;
  s.sample.left_count = ls_ * last_l_;
  s.sample.right_count = rs_ * last_r_;
  s.sample.flags = flags;
  s.device_utime = device_utime;
  s.recv_utime = recv_utime;
  return outgoing(s);
}

void EncoderMessageBuilder::deviceReset() {
  base_l_ = last_l_;
  base_r_ = last_r_;
  ul_ = Unwrap32();
  ur_ = Unwrap32();
}

McuDecoder::McuDecoder(const EncoderDeviceConfig& c)
    : b_(c.left_sign, c.right_sign), map_(c.max_clock_drift), byte_us_(10.0e6 / c.baud) {}

void McuDecoder::streamRestarted() {
  // A new connection: the board may have been running (or rebooted) meanwhile; start the clock map afresh.
  // (A wild or jumping board clock on a running connection is rejected and counted by the map itself.)
  map_.reset();
}

void McuDecoder::decode(const uint8_t* data, size_t n, int64_t recv, std::vector<Outgoing>& out) {
  frames_.clear();
  p_.feed(data, n, frames_);
  for (const McuCounts& f : frames_) {
    const bool reset =
        (f.flags & McuParser::kFlagReset) || (last_seq_ >= 0 && f.seq < static_cast<uint64_t>(last_seq_) && f.seq < 16);
    if (reset && last_seq_ >= 0) {
      ++resets_;
      b_.deviceReset();
      clock_ = Unwrap32();
      map_.reset();  // keeps the configured max drift
    } else if (last_seq_ >= 0 && f.seq != static_cast<uint32_t>(last_seq_ + 1)) {
      gaps_ += static_cast<uint32_t>(f.seq - static_cast<uint32_t>(last_seq_) - 1);
    }
    last_seq_ = f.seq;
    if (f.flags & (McuParser::kFlagLeftFault | McuParser::kFlagRightFault)) ++faults_;
    const int64_t t_end = recv - static_cast<int64_t>(std::llround(static_cast<double>(f.bytes_after) * byte_us_));
    const int64_t dev = clock_.update(f.device_time_us);
    // The latch happened before the frame went out: the earliest host time is the end minus the wire time.
    const int64_t t_sent = t_end - static_cast<int64_t>(std::llround(23 * byte_us_));
    const int64_t utime = map_.update(dev, t_sent);  // a wild board time: stamped with t_sent, counted
    out.push_back(b_.make(utime, dev, t_end, static_cast<uint32_t>(f.left), static_cast<uint32_t>(f.right),
                          static_cast<int32_t>(f.flags)));
  }
}

Counters McuDecoder::counters() const {
  const auto& c = p_.counters();
  return {{"frames", c.frames},
          {"crc_errors", c.crc_errors},
          {"skipped_bytes", c.skipped_bytes},
          {"unknown_types", c.unknown_types},
          {"device_seq_gaps", gaps_},
          {"device_resets", resets_},
          {"counter_faults", faults_},
          {"clock_rejected", map_.rejected()},
          {"clock_resyncs", map_.resyncs()}};
}

CounterEventDecoder::CounterEventDecoder(const EncoderDeviceConfig& c)
    : b_(c.left_sign, c.right_sign),
      map_(c.max_clock_drift),
      left_id_(countIndex(c.left_count)),
      right_id_(countIndex(c.right_count)) {}

void CounterEventDecoder::decode(const uint8_t* data, size_t n, int64_t recv, std::vector<Outgoing>& out) {
  ev_.clear();
  p_.feed(data, n, ev_);
  for (const CounterEvent& e : ev_) {
    const bool is_left = e.parent == left_id_, is_right = e.parent == right_id_;
    if (!is_left && !is_right) continue;
    if (is_left) {
      if (have_left_) ++unpaired_;  // a left count without its right partner
      pending_ = e;
      have_left_ = true;
      continue;
    }
    if (!have_left_ || pending_.timestamp_ns != e.timestamp_ns) {
      ++unpaired_;
      have_left_ = false;
      continue;
    }
    have_left_ = false;
    // CLOCK_MONOTONIC ns mapped to the host clock (itself CLOCK_MONOTONIC + an epoch offset).
    const int64_t mono_us = static_cast<int64_t>(e.timestamp_ns / 1000);
    const int64_t utime = map_.update(mono_us, recv);
    out.push_back(
        b_.make(utime, mono_us, recv, static_cast<uint32_t>(pending_.value), static_cast<uint32_t>(e.value), 0));
  }
}

Counters CounterEventDecoder::counters() const {
  return {{"events", p_.events()},
          {"error_events", p_.errorEvents()},
          {"unpaired_events", unpaired_},
          {"clock_rejected", map_.rejected()},
          {"clock_resyncs", map_.resyncs()}};
}

void SysfsDecoder::decode(const uint8_t* data, size_t n, int64_t recv, std::vector<Outgoing>& out) {
  c_.clear();
  p_.feed(data, n, c_);
  for (const SysfsCounts& c : c_) {
    out.push_back(b_.make(recv, 0, recv, static_cast<uint32_t>(c.left), static_cast<uint32_t>(c.right), 0));
  }
}

}  // namespace mocart::drivers
