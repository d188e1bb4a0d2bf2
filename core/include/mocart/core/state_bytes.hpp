// The byte form of a method's resumable state (checkpoint.hpp): fixed-width little-endian fields appended to a
// buffer, read back with bounds checks. Pure (standard library and Eigen only): bytes in, bytes out.
#pragma once

#include "mocart/core/bytes.hpp"
#include "mocart/core/samples.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

namespace mocart {

class StateWriter {
 public:
  void u8(uint8_t v) { b_.push_back(v); }
  void boolean(bool v) { u8(v ? 1 : 0); }
  void i64(int64_t v) { appendLe64(b_, static_cast<uint64_t>(v)); }
  void f64(double v) {
    uint64_t u;
    std::memcpy(&u, &v, 8);
    appendLe64(b_, u);
  }
  void str(const std::string& s) {
    i64(static_cast<int64_t>(s.size()));
    b_.insert(b_.end(), s.begin(), s.end());
  }
  void bytes(const std::vector<uint8_t>& v) {
    i64(static_cast<int64_t>(v.size()));
    b_.insert(b_.end(), v.begin(), v.end());
  }
  template <int R, int C>
  void mat(const Eigen::Matrix<double, R, C>& m) {
    for (int i = 0; i < R * C; ++i) f64(m.data()[i]);
  }
  void encoder(const EncoderSample& e) {
    i64(e.time_us), i64(e.seq), i64(e.left_count), i64(e.right_count), i64(e.flags);
  }
  void optEncoder(const std::optional<EncoderSample>& e) {
    boolean(e.has_value());
    if (e) encoder(*e);
  }
  const std::vector<uint8_t>& data() const { return b_; }
  std::vector<uint8_t>& data() { return b_; }

 private:
  std::vector<uint8_t> b_;
};

/// Reads what StateWriter wrote. A read past the end (or an absurd length) sets fail() and returns zeros: the
/// caller checks ok() once at the end.
class StateReader {
 public:
  StateReader(const uint8_t* p, size_t n) : p_(p), n_(n) {}
  explicit StateReader(const std::vector<uint8_t>& v) : StateReader(v.data(), v.size()) {}
  bool ok() const { return ok_; }
  bool atEnd() const { return pos_ == n_; }
  size_t remaining() const { return n_ - pos_; }
  uint8_t u8() { return take(1) ? p_[pos_ - 1] : 0; }
  bool boolean() {
    const uint8_t v = u8();
    if (v > 1) ok_ = false;
    return v == 1;
  }
  int64_t i64() { return take(8) ? static_cast<int64_t>(le64(p_ + pos_ - 8)) : 0; }
  double f64() {
    if (!take(8)) return 0.0;
    const uint64_t u = le64(p_ + pos_ - 8);
    double v;
    std::memcpy(&v, &u, 8);
    return v;
  }
  std::string str() {
    const int64_t n = i64();
    if (n < 0 || static_cast<uint64_t>(n) > remaining()) return ok_ = false, std::string();
    std::string s(reinterpret_cast<const char*>(p_ + pos_), static_cast<size_t>(n));
    pos_ += static_cast<size_t>(n);
    return s;
  }
  std::vector<uint8_t> bytes() {
    const int64_t n = i64();
    if (n < 0 || static_cast<uint64_t>(n) > remaining()) return ok_ = false, std::vector<uint8_t>();
    std::vector<uint8_t> v(p_ + pos_, p_ + pos_ + n);
    pos_ += static_cast<size_t>(n);
    return v;
  }
  /// A count of items each at least min_item_bytes long: fails (0) if they cannot fit in what is left.
  size_t count(size_t min_item_bytes) {
    const int64_t n = i64();
    if (n < 0 || (min_item_bytes > 0 && static_cast<uint64_t>(n) > remaining() / min_item_bytes)) return ok_ = false, 0;
    return static_cast<size_t>(n);
  }
  template <int R, int C>
  void mat(Eigen::Matrix<double, R, C>& m) {
    for (int i = 0; i < R * C; ++i) m.data()[i] = f64();
  }
  /// An int64 that must fit an int32 (else the bytes are malformed: a decoded state re-encodes to the same bytes).
  int32_t i32in64() {
    const int64_t v = i64();
    if (v < INT32_MIN || v > INT32_MAX) ok_ = false;
    return static_cast<int32_t>(v);
  }
  EncoderSample encoder() {
    EncoderSample e;
    e.time_us = i64(), e.seq = i64(), e.left_count = i64(), e.right_count = i64();
    e.flags = i32in64();
    return e;
  }
  std::optional<EncoderSample> optEncoder() {
    if (!boolean()) return std::nullopt;
    return encoder();
  }

 private:
  bool take(size_t k) {
    if (!ok_ || remaining() < k) return ok_ = false, false;
    pos_ += k;
    return true;
  }
  const uint8_t* p_;
  size_t n_;
  size_t pos_ = 0;
  bool ok_ = true;
};

}  // namespace mocart
