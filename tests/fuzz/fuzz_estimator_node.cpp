// EstimatorNode (the live estimator and mocart-offline) on hostile bus traffic. The first byte picks a
// configuration and the mode:
//   raw:        the rest is a sequence of [channel byte][u16 length][bytes]: arbitrary bytes on ENCODERS, GYRO,
//               MOCAP, MOCAP_POINTS, MOCAP_LAYOUT or another channel (seeded with real messages);
//   structured: the rest is a sequence of operations that each build a well-formed message from fuzz data
//               (stamps, sequence numbers, counts, rates, markers near a plausible session; with the "extreme"
//               bit, any int64), so the estimator's ordering, gap and stale logic is exercised.
// Invariants: handle() never throws; every output it publishes is a well-formed message of its channel's type.
#include "fuzz_input.hpp"
#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/convert.hpp"
#include "mocart/estimator_node.hpp"

#include <cmath>
#include <cstring>
#include <limits>

using namespace mocart;

namespace {

const char* const kLabels[] = {"L_HEEL", "L_INSTEP", "L_TOE", "R_HEEL", "R_INSTEP", "R_TOE", "", "PELVIS"};

void checkOutput(const std::string& ch, const std::vector<uint8_t>& b) {
  bool ok = false;
  std::string why;
  if (ch == channels::kMarkersWorldPoints)
    ok = decode<markers_world_points_t>(b.data(), b.size(), &why).has_value();
  else if (ch == channels::kMarkersWorldLayout)
    ok = compact::soundLayout(b.data(), b.size()) || (why = "not a sound layout", false);
  else if (ch.rfind("CART_POSE_", 0) == 0)
    ok = decode<cart_pose_t>(b.data(), b.size(), &why).has_value();
  else
    why = "unexpected output channel";
  if (!ok) std::fprintf(stderr, "EstimatorNode published a bad message on %s: %s\n", ch.c_str(), why.c_str());
  FUZZ_CHECK(ok);
}

struct Track {
  int64_t t = 1700000000000000, seq = 0;
};

int64_t stamp(fuzz::Input& in, Track& s, bool extreme) {
  if (extreme && (in.u8() & 1)) return in.i64();
  s.t += static_cast<int16_t>(in.u16()) * 10;  // -0.33 s .. +0.33 s from the stream's last stamp
  return s.t;
}
int64_t sequence(fuzz::Input& in, Track& s, bool extreme) {
  if (extreme && (in.u8() & 1)) return in.i64();
  s.seq += static_cast<int8_t>(in.u8()) % 4 == 0 ? 0 : 1 + (in.u8() % 8 == 0 ? static_cast<int8_t>(in.u8()) : 0);
  return s.seq;
}
double value(fuzz::Input& in, double scale) {
  const uint8_t k = in.u8();
  if (k == 0xFF) return std::numeric_limits<double>::quiet_NaN();
  if (k == 0xFE) return std::numeric_limits<double>::infinity();
  if (k == 0xFD) return 1e300;
  return static_cast<int16_t>(in.u16()) * scale;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  fuzz::Input in(data, size);
  const uint8_t mode = in.u8();
  EstimatorConfig cfg;
  cfg.reorder_window_s = (mode & 2) ? 0.0 : (mode & 4) ? 60.0 : 0.2;  // config bounds: [0, 60]
  cfg.stale_timeout_s = (mode & 8) ? 3600.0 : 0.5;                    // (0, 3600]
  cfg.expected = {(mode & 16) == 0, true, (mode & 32) == 0};
  cfg.markers_method = static_cast<Method>(1 + (mode >> 6));
  EstimatorNode node(cfg, [](const std::string& ch, const std::vector<uint8_t>& b, int64_t) { checkOutput(ch, b); });
  int64_t bad = 0;
  if (mode & 1) {
    const char* const chans[] = {channels::kEncoders,    channels::kGyro,        channels::kMocap,
                                 channels::kMocapPoints, channels::kMocapLayout, "STATUS_GYRO"};
    while (!in.empty()) {
      const char* ch = chans[in.u8() % 6];
      const auto b = in.bytes(in.u16() % 2048);
      if (!node.handle(ch, b.data(), b.size())) ++bad;
    }
  } else {
    Track enc, gyr, moc;
    int64_t left = 0, right = 0, frame = 0;
    while (!in.empty()) {
      const uint8_t op = in.u8();
      const bool extreme = op & 0x80;
      std::vector<uint8_t> b;
      const char* ch = nullptr;
      switch (op % 4) {
        case 0: {
          encoders_t m{};
          m.utime = stamp(in, enc, extreme);
          m.seq = sequence(in, enc, extreme);
          left += static_cast<int16_t>(in.u16()) / 64;
          right += static_cast<int16_t>(in.u16()) / 64;
          m.left_count = extreme && (op & 0x40) ? in.i64() : left;
          m.right_count = extreme && (op & 0x20) ? in.i64() : right;
          m.flags = in.u8() % 16 == 0 ? static_cast<int32_t>(in.u8()) : 0;
          m.recv_utime = m.device_utime = m.utime;
          b = encode(m);
          ch = channels::kEncoders;
          break;
        }
        case 1: {
          gyro_t m{};
          m.utime = stamp(in, gyr, extreme);
          m.seq = sequence(in, gyr, extreme);
          m.yaw_rate_radps = value(in, 1e-4);
          m.delta_angle_rad = (op & 0x10) ? std::numeric_limits<double>::quiet_NaN() : value(in, 1e-6);
          m.dt_s = (op & 0x20) ? value(in, 1e-5) : 0.01;
          m.valid = (op & 0x40) == 0;
          m.temperature_c = 25;
          m.recv_utime = m.utime;
          b = encode(m);
          ch = channels::kGyro;
          break;
        }
        case 2: {
          mocap_frame_t m{};
          m.utime = stamp(in, moc, extreme);
          m.seq = sequence(in, moc, extreme);
          m.frame_number = extreme ? in.i64() : ++frame;
          const int n = in.u8() % 12;
          for (int i = 0; i < n; ++i) {
            marker_t k{};
            k.label = kLabels[in.u8() % 8];
            k.id = i;
            k.x_m = value(in, 1e-3);
            k.y_m = value(in, 1e-3);
            k.z_m = value(in, 1e-4);
            k.visible = in.u8() % 8 != 0;
            k.residual_m = 0.0003f;
            m.markers.push_back(k);
          }
          m.num_markers = n;
          m.recv_utime = m.device_utime = m.utime;
          b = encode(m);
          ch = channels::kMocap;
          break;
        }
        default: {  // a raw, possibly broken, message on a sensor channel
          const char* const chans[] = {channels::kEncoders, channels::kGyro, channels::kMocap};
          ch = chans[in.u8() % 3];
          b = in.bytes(in.u8());
          break;
        }
      }
      if (in.u8() % 16 == 0 && !b.empty())
        b[in.u8() % b.size()] ^= static_cast<uint8_t>(1 + in.u8());  // a flipped byte
      if (!node.handle(ch, b.data(), b.size())) ++bad;
    }
  }
  node.flush();
  FUZZ_CHECK(node.decodeErrors() == bad);
  for (const auto& [name, v] : node.counters()) {
    if (v < 0) std::fprintf(stderr, "counter %s = %lld\n", name.c_str(), static_cast<long long>(v));
    FUZZ_CHECK(v >= 0);
  }
  return 0;
}
