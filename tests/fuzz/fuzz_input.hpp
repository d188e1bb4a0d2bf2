// Helpers shared by the fuzz targets: a reader that takes typed values from the fuzz input (zero when it runs out),
// chunked feeding, and the check that aborts on a broken invariant (libFuzzer reports an abort as a crash).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include <unistd.h>

#define FUZZ_CHECK(cond)                                                                       \
  do {                                                                                         \
    if (!(cond)) {                                                                             \
      std::fprintf(stderr, "fuzz invariant broken at %s:%d: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                            \
    }                                                                                          \
  } while (0)

namespace mocart::fuzz {

class Input {
 public:
  Input(const uint8_t* p, size_t n) : p_(p), n_(n) {}
  size_t left() const { return n_ - pos_; }
  bool empty() const { return pos_ >= n_; }
  uint8_t u8() { return pos_ < n_ ? p_[pos_++] : 0; }
  uint16_t u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }
  uint32_t u32() { return static_cast<uint32_t>(u16()) | (static_cast<uint32_t>(u16()) << 16); }
  uint64_t u64() { return static_cast<uint64_t>(u32()) | (static_cast<uint64_t>(u32()) << 32); }
  int64_t i64() { return static_cast<int64_t>(u64()); }
  /// Up to n bytes (fewer at the end).
  std::vector<uint8_t> bytes(size_t n) {
    n = std::min(n, left());
    std::vector<uint8_t> v(p_ + pos_, p_ + pos_ + n);
    pos_ += n;
    return v;
  }
  /// Everything not yet taken.
  std::vector<uint8_t> rest() { return bytes(left()); }
  const uint8_t* data() const { return p_ + pos_; }
  void skip(size_t n) { pos_ += std::min(n, left()); }

 private:
  const uint8_t* p_;
  size_t n_;
  size_t pos_ = 0;
};

/// Calls feed(ptr, len) over data in chunks of 1..max_chunk bytes (max_chunk 0: all at once).
template <class F>
void chunked(const uint8_t* data, size_t n, size_t max_chunk, F&& feed) {
  if (max_chunk == 0) {
    feed(data, n);
    return;
  }
  size_t pos = 0, k = 0;
  while (pos < n) {
    const size_t c = std::min(n - pos, 1 + (k++ * 7919) % max_chunk);  // varying chunk sizes, deterministic
    feed(data + pos, c);
    pos += c;
  }
}

/// A frame parser (feed(bytes, n, out) appending frames that carry bytes_after) fed the fuzz input in chunks whose
/// sizes the first byte picks; checks that every frame ends inside the bytes fed so far. Returns the frames.
template <class Parser, class Frame>
std::vector<Frame> feedInChunks(Parser& p, const uint8_t* data, size_t size) {
  std::vector<Frame> out;
  size_t fed = 0;
  chunked(data + 1, size - 1, data[0] % 48, [&](const uint8_t* b, size_t n) {
    const size_t before = out.size();
    fed += n;
    p.feed(b, n, out);
    // A frame may end in an earlier chunk (found after a failed candidate that was waiting for more bytes).
    for (size_t i = before; i < out.size(); ++i) FUZZ_CHECK(out[i].bytes_after < fed);
  });
  return out;
}

/// The files writeTemp made, removed when the process exits (a fuzz run or a replay leaves nothing in /tmp).
struct TempFiles {
  std::set<std::string> paths;
  ~TempFiles() {
    for (const std::string& p : paths) std::remove(p.c_str());
  }
};
inline TempFiles& tempFiles() {
  static TempFiles files;
  return files;
}

/// Writes data to a file of this process in /tmp (for the targets whose code under test reads a path).
inline std::string writeTemp(const uint8_t* data, size_t n, const char* suffix) {
  const std::string path = "/tmp/mocart_fuzz_" + std::to_string(getpid()) + suffix;
  tempFiles().paths.insert(path);
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (n && std::fwrite(data, 1, n, f) != n) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace mocart::fuzz
