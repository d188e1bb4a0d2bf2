#include "mocart/log_chunk.hpp"

#include <lz4.h>
#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <mocart/log_chunk_t.hpp>

#include "mocart/core/bytes.hpp"

namespace mocart::chunk {
namespace {

constexpr size_t kEventHeader = 28;  // an LCM log event's header: sync, event number, timestamp, two lengths

void putVarint(std::vector<uint8_t>& b, uint64_t v) {
  while (v >= 0x80) {
    b.push_back(static_cast<uint8_t>(v | 0x80));
    v >>= 7;
  }
  b.push_back(static_cast<uint8_t>(v));
}
uint64_t zigzag(int64_t v) { return (static_cast<uint64_t>(v) << 1) ^ static_cast<uint64_t>(v >> 63); }
int64_t unzigzag(uint64_t v) { return static_cast<int64_t>(v >> 1) ^ -static_cast<int64_t>(v & 1); }

/// Reads the body front to back; every read checks the bounds (ok() false after any that did not fit).
class Cursor {
 public:
  Cursor(const std::vector<uint8_t>& b) : p_(b.data()), end_(b.data() + b.size()) {}
  uint64_t varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p_ == end_) return fail();
      const uint8_t c = *p_++;
      v |= static_cast<uint64_t>(c & 0x7f) << shift;
      if (!(c & 0x80)) return v;
    }
    return fail();
  }
  const uint8_t* take(size_t n) {
    if (!ok_ || static_cast<size_t>(end_ - p_) < n) return fail(), nullptr;
    const uint8_t* at = p_;
    p_ += n;
    return at;
  }
  size_t left() const { return static_cast<size_t>(end_ - p_); }
  bool ok() const { return ok_; }

 private:
  uint64_t fail() {
    ok_ = false;
    p_ = end_;
    return 0;
  }
  const uint8_t* p_;
  const uint8_t* end_;
  bool ok_ = true;
};

// The payloads' XORed byte columns, 8 rows by 8 columns at a time: 8 rows' bytes loaded as 64-bit words, XORed,
// transposed as an 8 x 8 byte matrix in registers, stored as 8 columns' bytes (a loop over single bytes was a tenth
// of mocart-offline's run). rows[0] is the row before the first (zeros), rows[1 + k] row k. The edges that do not
// fill an 8 x 8 block go byte by byte.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the 8 x 8 transpose takes byte i of a word as column i");

uint64_t load64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}
void store64(uint8_t* p, uint64_t v) { std::memcpy(p, &v, 8); }

/// Swaps the bytes of a and b under mask m (of a, shifted by sh) with b's: one stage of the 8 x 8 transpose.
inline void swapBlocks(uint64_t& a, uint64_t& b, int sh, uint64_t m) {
  const uint64_t t = ((a >> sh) ^ b) & m;
  a ^= t << sh;
  b ^= t;
}

/// a[i] byte j -> a[j] byte i: 4 x 4 blocks swapped, then 2 x 2 within them, then single bytes.
inline __attribute__((always_inline)) void transpose8(uint64_t a[8]) {
  constexpr uint64_t k4 = 0x00000000FFFFFFFFull, k2 = 0x0000FFFF0000FFFFull, k1 = 0x00FF00FF00FF00FFull;
  swapBlocks(a[0], a[4], 32, k4);
  swapBlocks(a[1], a[5], 32, k4);
  swapBlocks(a[2], a[6], 32, k4);
  swapBlocks(a[3], a[7], 32, k4);
  swapBlocks(a[0], a[2], 16, k2);
  swapBlocks(a[1], a[3], 16, k2);
  swapBlocks(a[4], a[6], 16, k2);
  swapBlocks(a[5], a[7], 16, k2);
  swapBlocks(a[0], a[1], 8, k1);
  swapBlocks(a[2], a[3], 8, k1);
  swapBlocks(a[4], a[5], 8, k1);
  swapBlocks(a[6], a[7], 8, k1);
}

void toColumns(const uint8_t* const* rows, size_t n, size_t len, uint8_t* col) {
  const size_t n8 = n / 8 * 8, len8 = len / 8 * 8;
  uint64_t a[8];
  for (size_t k0 = 0; k0 < n8; k0 += 8) {
    for (size_t j0 = 0; j0 < len8; j0 += 8) {
      for (size_t i = 0; i < 8; ++i) a[i] = load64(rows[k0 + i + 1] + j0) ^ load64(rows[k0 + i] + j0);
      transpose8(a);
      for (size_t i = 0; i < 8; ++i) store64(col + (j0 + i) * n + k0, a[i]);
    }
  }
  for (size_t j = 0; j < len; ++j) {  // the edges
    for (size_t k = j < len8 ? n8 : 0; k < n; ++k) col[j * n + k] = rows[k + 1][j] ^ rows[k][j];
  }
}

void fromColumns(const uint8_t* col, size_t n, size_t len, uint8_t* const* rows) {
  const size_t n8 = n / 8 * 8, len8 = len / 8 * 8;
  uint64_t a[8];
  // Row k needs row k - 1 whole: the blocks of rows in order, and the edge columns of each row with it.
  for (size_t k0 = 0; k0 < n; k0 += 8) {
    if (k0 < n8) {
      for (size_t j0 = 0; j0 < len8; j0 += 8) {
        for (size_t i = 0; i < 8; ++i) a[i] = load64(col + (j0 + i) * n + k0);
        transpose8(a);
        for (size_t i = 0; i < 8; ++i) store64(rows[k0 + i + 1] + j0, a[i] ^ load64(rows[k0 + i] + j0));
      }
    }
    for (size_t k = k0; k < std::min(n, k0 + 8); ++k) {
      for (size_t j = k < n8 ? len8 : 0; j < len; ++j) rows[k + 1][j] = col[j * n + k] ^ rows[k][j];
    }
  }
}

/// A chunk body's channel table into the first entries of channels (no string freed from one chunk to the next):
/// how many, 0 if it is damaged (a chunk has 1 to `events` channels).
size_t readChannels(Cursor& c, size_t events, std::vector<std::string>& channels) {
  const uint64_t nch = c.varint();
  if (!c.ok() || nch < 1 || nch > events) return 0;
  if (channels.size() < nch) channels.resize(nch);
  for (size_t i = 0; i < nch; ++i) {
    const uint64_t n = c.varint();
    const uint8_t* s = c.take(n);
    if (!s) return 0;
    channels[i].assign(reinterpret_cast<const char*>(s), n);
  }
  return nch;
}

uint32_t crcOf(const std::vector<uint8_t>& b) {
  return static_cast<uint32_t>(::crc32(0L, b.data(), static_cast<uInt>(b.size())));
}

}  // namespace

uint32_t Packer::channelIndex(std::string_view channel) {
  // A chunk has a handful of channels, and an event is most often of the channel of one of the last few.
  for (size_t i = nchannels_; i-- > 0;) {
    if (channels_[i] == channel) return static_cast<uint32_t>(i);
  }
  if (nchannels_ == channels_.size()) channels_.emplace_back();
  channels_[nchannels_].assign(channel);
  return static_cast<uint32_t>(nchannels_++);
}

void Packer::add(int64_t event_number, int64_t timestamp_us, std::string_view channel, const void* data, size_t len,
                 bool tagged) {
  const auto* d = static_cast<const uint8_t*>(data);
  items_.push_back({event_number, timestamp_us, channelIndex(channel), data_.size(), len});
  data_.insert(data_.end(), d, d + len);
  tagged_ += tagged ? 1 : 0;
  plain_bytes_ += kEventHeader + channel.size() + len;
}

void Packer::pack(std::vector<uint8_t>& out) {
  body_.clear();
  putVarint(body_, nchannels_);
  for (size_t i = 0; i < nchannels_; ++i) {
    putVarint(body_, channels_[i].size());
    body_.insert(body_.end(), channels_[i].begin(), channels_[i].end());
  }
  int64_t prev_ts = items_.front().timestamp_us, prev_num = items_.front().event_number - 1;
  for (const Item& it : items_) {
    putVarint(body_, it.channel);
    putVarint(body_, zigzag(it.timestamp_us - prev_ts));
    putVarint(body_, zigzag(it.event_number - prev_num - 1));
    putVarint(body_, it.size);
    prev_ts = it.timestamp_us;
    prev_num = it.event_number;
  }
  // Each channel's payloads, in the channels' order: XORed byte columns when they are all of one size.
  std::vector<const Item*>& of = of_;
  for (uint32_t c = 0; c < nchannels_; ++c) {
    of.clear();
    for (const Item& it : items_) {
      if (it.channel == c) of.push_back(&it);
    }
    const size_t n = of.size(), len = of.front()->size;
    const bool columns = n >= 2 && std::all_of(of.begin(), of.end(), [&](const Item* i) { return i->size == len; });
    body_.push_back(columns ? 1 : 0);
    const size_t base = body_.size();
    if (!columns) {
      for (const Item* i : of)
        body_.insert(body_.end(), data_.begin() + i->offset, data_.begin() + i->offset + i->size);
      continue;
    }
    body_.resize(base + n * len);
    rows_.resize(n + 1);
    zeros_.assign(len, 0);
    rows_[0] = zeros_.data();  // the row before the first: XOR with zeros leaves it as it is
    for (size_t k = 0; k < n; ++k) rows_[k + 1] = data_.data() + of[k]->offset;
    toColumns(rows_.data(), n, len, body_.data() + base);
  }

  ::mocart::log_chunk_t m;
  m.data.swap(msg_data_);  // its capacity kept from one chunk to the next
  m.utime = items_.front().timestamp_us;
  m.first_event = items_.front().event_number;
  m.num_events = static_cast<int32_t>(items_.size());
  m.body_bytes = static_cast<int32_t>(body_.size());
  packed_.resize(static_cast<size_t>(LZ4_compressBound(m.body_bytes)));
  const int z =
      LZ4_compress_default(reinterpret_cast<const char*>(body_.data()), reinterpret_cast<char*>(packed_.data()),
                           m.body_bytes, static_cast<int>(packed_.size()));
  if (z > 0 && static_cast<size_t>(z) < body_.size()) {
    m.codec = ::mocart::log_chunk_t::CODEC_LZ4;
    m.data.clear();  // clear and insert, not assign: the capacity grows geometrically, not to each new size
    m.data.insert(m.data.end(), packed_.begin(), packed_.begin() + z);
  } else {
    m.codec = ::mocart::log_chunk_t::CODEC_NONE;
    m.data.clear();
    m.data.insert(m.data.end(), body_.begin(), body_.end());
  }
  m.num_bytes = static_cast<int32_t>(m.data.size());
  m.data_crc32 = static_cast<int32_t>(crcOf(m.data));
  out.resize(static_cast<size_t>(m.getEncodedSize()));
  m.encode(out.data(), 0, static_cast<int>(out.size()));
  msg_data_.swap(m.data);
  nchannels_ = 0;
  items_.clear();
  data_.clear();
  tagged_ = plain_bytes_ = 0;
}

bool isChunk(const uint8_t* msg, size_t len) {
  if (len < 8) return false;
  uint64_t h = 0;
  for (int i = 0; i < 8; ++i) h = (h << 8) | msg[i];
  return h == static_cast<uint64_t>(::mocart::log_chunk_t::getHash());
}

bool Unpacker::unpack(const uint8_t* msg, size_t len, std::string& why) {
  events_.clear();
  declared_ = 0;
  chunk_events_ = chunk_plain_bytes_ = 0;
  if (!isChunk(msg, len)) return why = "not a log_chunk_t (another fingerprint)", false;
  // Read by hand, not by lcm-gen's decoder (which sizes data from num_bytes before any check): the fingerprint,
  // utime, first_event, num_events, codec, body_bytes, num_bytes, data_crc32, data[num_bytes].
  constexpr size_t kFixed = 8 + 8 + 8 + 4 + 1 + 4 + 4 + 4;
  if (len < kFixed) return why = "a log_chunk_t truncated", false;
  const uint8_t* p = msg + 8;
  const auto utime = static_cast<int64_t>(be64(p)), first_event = static_cast<int64_t>(be64(p + 8));
  const auto num_events = static_cast<int32_t>(be32(p + 16));
  const auto codec = static_cast<int8_t>(p[20]);
  const auto body_bytes = static_cast<int32_t>(be32(p + 21)), num_bytes = static_cast<int32_t>(be32(p + 25));
  declared_ = std::max<int64_t>(0, num_events);  // what is lost if it goes no further, as far as its header says
  if (num_bytes < 0 || len - kFixed != static_cast<size_t>(num_bytes)) {
    return why = "a log_chunk_t truncated, or with bytes after it", false;
  }
  const uint8_t* data = msg + kFixed;
  if (static_cast<uint32_t>(::crc32(0L, data, static_cast<uInt>(num_bytes))) != be32(p + 29)) {
    return why = "a log_chunk_t that fails its CRC", false;
  }
  // Every event takes at least 4 bytes of the body's table.
  if (num_events < 1 || body_bytes < 0 || static_cast<size_t>(body_bytes) > kMaxBodyBytes ||
      num_events > body_bytes / 4) {
    return why = "a log_chunk_t with " + std::to_string(num_events) + " events in a body of " +
                 std::to_string(body_bytes) + " bytes",
           false;
  }
  body_.resize(static_cast<size_t>(body_bytes));
  if (codec == ::mocart::log_chunk_t::CODEC_LZ4) {
    const int got = LZ4_decompress_safe(reinterpret_cast<const char*>(data), reinterpret_cast<char*>(body_.data()),
                                        num_bytes, body_bytes);
    if (got != body_bytes) return why = "a log_chunk_t whose LZ4 block does not unpack to its body", false;
  } else if (codec == ::mocart::log_chunk_t::CODEC_NONE && num_bytes == body_bytes) {
    std::copy(data, data + num_bytes, body_.begin());
  } else {
    return why = "a log_chunk_t of unknown codec " + std::to_string(codec) + " or size", false;
  }
  events_.resize(static_cast<size_t>(num_events));
  events_.front().timestamp_us = utime;
  events_.front().event_number = first_event;
  if (!parse(why)) return events_.clear(), false;
  return true;
}

bool Unpacker::parse(std::string& why) {
  Cursor c(body_);
  const size_t nch = readChannels(c, events_.size(), channels_);
  if (!nch) return why = "a log_chunk_t body with a bad channel table", false;
  wanted_.assign(nch, true);
  if (want_) {
    for (size_t i = 0; i < nch; ++i) wanted_[i] = want_(channels_[i]);
  }
  // The event table; payload offsets in out_ in event order.
  std::vector<uint32_t>& chan = chan_;
  chan.resize(events_.size());
  size_t total = 0;
  int64_t ts = events_.front().timestamp_us, num = events_.front().event_number - 1;
  for (size_t i = 0; i < events_.size(); ++i) {
    const uint64_t ci = c.varint();
    ts += unzigzag(c.varint());
    num += unzigzag(c.varint()) + 1;
    const uint64_t size = c.varint();
    if (!c.ok() || ci >= nch || size > c.left() - std::min(c.left(), total)) {
      return why = "a log_chunk_t body with a bad event table", false;
    }
    chan[i] = static_cast<uint32_t>(ci);
    events_[i] = Event{num, ts, channels_[ci], nullptr, static_cast<size_t>(size)};
    total += size;
  }
  out_.resize(total);
  std::vector<size_t>& off = off_;
  off.resize(events_.size());
  for (size_t i = 0, o = 0; i < events_.size(); o += events_[i].size, ++i) off[i] = o;
  std::vector<size_t>& of = of_;
  size_t plain = 0;  // the events' headers and channels, as a plain log holds them
  for (uint32_t ch = 0; ch < nch; ++ch) {
    of.clear();
    for (size_t i = 0; i < events_.size(); ++i) {
      if (chan[i] == ch) of.push_back(i);
    }
    const uint8_t* form = c.take(1);
    if (!form || of.empty() || *form > 1) return why = "a log_chunk_t body with a bad payload section", false;
    plain += of.size() * (kEventHeader + channels_[ch].size());
    const size_t n = of.size(), len = events_[of[0]].size;
    if (*form == 0) {
      for (size_t i : of) {
        const uint8_t* p = c.take(events_[i].size);
        if (!p) return why = "a log_chunk_t body shorter than its payloads", false;
        if (wanted_[ch]) std::memcpy(out_.data() + off[i], p, events_[i].size);
      }
      continue;
    }
    if (!std::all_of(of.begin(), of.end(), [&](size_t i) { return events_[i].size == len; })) {
      return why = "a log_chunk_t body with columns of payloads of several sizes", false;
    }
    const uint8_t* col = c.take(n * len);
    if (!col) return why = "a log_chunk_t body shorter than its payloads", false;
    if (!wanted_[ch]) continue;
    zeros_.assign(len, 0);
    rows_.resize(n + 1);
    rows_[0] = zeros_.data();
    for (size_t k = 0; k < n; ++k) rows_[k + 1] = out_.data() + off[of[k]];
    fromColumns(col, n, len, rows_.data());
  }
  if (c.left()) return why = "a log_chunk_t body with bytes after its last payload", false;
  chunk_events_ = events_.size();
  chunk_plain_bytes_ = plain + total;
  if (!want_) {
    for (size_t i = 0; i < events_.size(); ++i) events_[i].data = out_.data() + off[i];
    return true;
  }
  size_t kept = 0;
  for (size_t i = 0; i < events_.size(); ++i) {
    if (!wanted_[chan[i]]) continue;
    events_[kept] = events_[i];
    events_[kept++].data = out_.data() + off[i];
  }
  events_.resize(kept);
  return true;
}

}  // namespace mocart::chunk
