#include "mocart/io/import.hpp"

#include "import_write.hpp"

#include "mocart/channels.hpp"
#include "mocart/config_table.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/bytes.hpp"
#include "mocart/core/clock_sync.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/logio.hpp"

#include <mocart/encoders_t.hpp>
#include <mocart/ground_truth_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/session_info_t.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace mocart::tools::import {
namespace {

constexpr double kDegToRad = kPi / 180.0;

/// The wire check for a fixed-size foreign type: the fingerprint, then exactly the type's size (LCM: big-endian,
/// no padding). Returns the payload after the fingerprint, or nullptr with the reason.
const uint8_t* payload(const std::vector<uint8_t>& b, uint64_t hash, size_t size, const char* type, std::string* why) {
  auto fail = [&](const std::string& r) -> const uint8_t* {
    if (why) *why = std::string(type) + ": " + r;
    return nullptr;
  };
  if (b.size() < 8) return fail("message of " + std::to_string(b.size()) + " bytes, shorter than a fingerprint");
  if (be64(b.data()) != hash) {
    char s[40];
    std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(be64(b.data())));
    return fail(std::string("fingerprint ") + s + " is not this type's");
  }
  if (b.size() != 8 + size) {
    return fail(std::to_string(b.size()) + " bytes, the type has " + std::to_string(8 + size));
  }
  return b.data() + 8;
}
int64_t i64(const uint8_t* p) { return static_cast<int64_t>(be64(p)); }
int32_t i32(const uint8_t* p) { return static_cast<int32_t>(be32(p)); }
double f64(const uint8_t* p) {
  const uint64_t u = be64(p);
  double d;
  std::memcpy(&d, &u, 8);
  return d;
}
template <class T>
std::optional<T> finite(T v, double x, const char* what, std::string* why) {
  if (std::isfinite(x)) return v;
  if (why) *why = std::string(what) + " is not finite";
  return std::nullopt;
}

}  // namespace

std::optional<ForeignEncoders> decodeMbotEncoders(const std::vector<uint8_t>& b, std::string* why) {
  const uint8_t* p = payload(b, kMbotEncoderHash, 8 + 8 + 8 + 2 + 2, "mbot_encoder_t", why);
  if (!p) return std::nullopt;
  return ForeignEncoders{i64(p), i64(p + 8), i64(p + 16)};  // left_delta, right_delta: redundant, not used
}

std::optional<ForeignGyro> decodeMbotImu(const std::vector<uint8_t>& b, std::string* why) {
  const uint8_t* p = payload(b, kMbotImuHash, 8 + 13 * 4, "mbot_imu_t", why);
  if (!p) return std::nullopt;
  const double z = beFloat(p + 8 + 2 * 4);  // gyro[2], deg/s
  return finite(ForeignGyro{i64(p), z * kDegToRad}, z, "mbot_imu_t.gyro[2]", why);
}

std::optional<ForeignPose> decodePoseXyt(const std::vector<uint8_t>& b, std::string* why) {
  const uint8_t* p = payload(b, kPoseXytHash, 8 + 3 * 4, "pose_xyt_t", why);
  if (!p) return std::nullopt;
  const ForeignPose pose{i64(p), beFloat(p + 8), beFloat(p + 12), beFloat(p + 16)};
  return finite(pose, pose.x_m + pose.y_m + pose.theta_rad, "pose_xyt_t x, y or theta", why);
}

std::optional<ForeignEncoders> decodeMaebotEncoders(const std::vector<uint8_t>& b, std::string* why) {
  const uint8_t* p = payload(b, kMaebotEncodersHash, 8 + 2 * 4, "maebot_encoders_t", why);
  if (!p) return std::nullopt;
  return ForeignEncoders{i64(p), i32(p + 8), i32(p + 12)};
}

std::optional<ForeignGyro> decodeMaebotImu(const std::vector<uint8_t>& b, std::string* why) {
  const uint8_t* p = payload(b, kMaebotImuHash, 8 + 9 * 8, "maebot_imu_t", why);
  if (!p) return std::nullopt;
  const double counts = f64(p + 8 + 5 * 8);  // raw_angular_velocity[2]
  return finite(ForeignGyro{i64(p), counts / kMaebotGyroLsbPerDegps * kDegToRad}, counts,
                "maebot_imu_t.raw_angular_velocity[2]", why);
}

const Robot& mbot2017() {
  // 1.540e-4 m per tick: 1632 ticks per revolution of a wheel of 0.080 m (1632 x 1.54e-4 / pi = 0.08000 m).
  static const Robot r{"mbot2017",
                       "MBOT_ENCODERS",
                       "MBOT_IMU",
                       "TRUE_POSE",
                       true,
                       0.04,
                       WheelGeometry{1632 * 1.540e-4 / kPi, 1632 * 1.540e-4 / kPi, 1632.0, 0.210},
                       "UMich ROB550 MBot (team code): 1.540e-4 m per tick, wheelbase 0.210 m",
                       "ODOMETRY and SLAM_POSE are the team's own estimates: not imported"};
  return r;
}

const Robot& maebot2016() {
  static const Robot r{"maebot2016",
                       "MAEBOT_ENCODERS",
                       "MAEBOT_IMU",
                       "",
                       false,
                       0.05,
                       WheelGeometry{0.100528 / kPi, 0.100528 / kPi, 1200.0, 0.08},
                       "Maebot (team code): wheel circumference 0.100528 m, 1200 ticks/rev, wheelbase 0.08 m",
                       "SLAM_POSE is the team's lidar SLAM pose, a reference and not ground truth: not imported"};
  return r;
}

const Robot* detectRobot(const std::string& log_path) {
  LogReader r(log_path);
  LogEvent ev;
  while (r.next(ev)) {
    for (const Robot* robot : {&mbot2017(), &maebot2016()}) {
      if (ev.channel == robot->encoders_channel) return robot;
    }
  }
  return nullptr;
}

namespace {

struct LogEventOut {
  int64_t log_us;
  std::string channel;
  std::vector<uint8_t> bytes;
};

/// One robot clock mapped to the log's receive times, stamps kept increasing per stream.
/// The MBot's link to the logging computer stalls for up to 1.6 s (samples then arrive in a burst): a latency of
/// seconds is a late delivery, not a clock jump, so the map's tolerance is 5 s (the drivers' default is 1 s).
ClockMapOptions importClockOptions() {
  ClockMapOptions o;
  o.tolerance_us = 5000000;
  return o;
}

struct DeviceStamps {
  PassiveClockMap map{importClockOptions()};
  MonotonicStamps mono;
  int64_t stamp(int64_t device_us, int64_t recv_us, Stats& st) {
    const ClockObservation r = map.observe(device_us, recv_us);
    if (r == ClockObservation::kRejected) ++st.clock_rejected;
    const int64_t t = r == ClockObservation::kRejected ? recv_us : map.toHost(device_us);
    if (recv_us - t > st.max_latency_us) st.max_latency_us = recv_us - t;
    return mono.next(t);
  }
};

}  // namespace

namespace {

/// One foreign log's conversion: its messages decoded, stamped and encoded as mocart's, in the input's order.
struct LcmImport {
  const Robot& robot;
  const bool mbot;
  Stats st;
  std::vector<LogEventOut> out;
  std::vector<std::pair<int64_t, ForeignPose>> truth;  // receive time, pose
  DeviceStamps enc_clock, imu_clock;
  MonotonicStamps imu_recv;
  int64_t enc_seq = 0, gyro_seq = 0, first_enc_us = -1, last_imu_device = 0, last_imu_stamp = 0;
  std::map<std::string, bool> reason_given;

  explicit LcmImport(const Robot& r) : robot(r), mbot(r.name == mbot2017().name) {
    st.robot = r.name;
    st.note = r.note;
  }

  void bad(const LogEvent& ev, const std::string& why) {
    ++st.undecodable[ev.channel];
    if (!reason_given[ev.channel]) st.reasons.push_back(ev.channel + ": " + why), reason_given[ev.channel] = true;
  }

  void encoders(const LogEvent& ev) {
    std::string why;
    const auto e = mbot ? decodeMbotEncoders(ev.data, &why) : decodeMaebotEncoders(ev.data, &why);
    if (!e) return bad(ev, why);
    encoders_t m{};
    m.utime = enc_clock.stamp(e->utime, ev.timestamp_us, st);
    m.seq = enc_seq++;
    m.device_utime = e->utime;
    m.recv_utime = ev.timestamp_us;
    m.left_count = e->left;
    m.right_count = e->right;
    if (first_enc_us < 0) first_enc_us = ev.timestamp_us;
    out.push_back({ev.timestamp_us, channels::kEncoders, encode(m)});
  }

  void imu(const LogEvent& ev) {
    std::string why;
    const auto g = mbot ? decodeMbotImu(ev.data, &why) : decodeMaebotImu(ev.data, &why);
    if (!g) return bad(ev, why);
    gyro_t m{};
    if (robot.imu_has_clock) {
      m.utime = imu_clock.stamp(g->utime, ev.timestamp_us, st);
      m.device_utime = g->utime;
      // The rate was sampled on the robot: the interval is the robot's.
      m.dt_s = gyro_seq == 0 ? robot.nominal_imu_period_s : static_cast<double>(g->utime - last_imu_device) * 1e-6;
      last_imu_device = g->utime;
    } else {
      m.utime = imu_recv.next(ev.timestamp_us);
      m.device_utime = 0;  // its utime is a constant: no clock
      m.dt_s = gyro_seq == 0 ? robot.nominal_imu_period_s : static_cast<double>(m.utime - last_imu_stamp) * 1e-6;
    }
    last_imu_stamp = m.utime;
    m.seq = gyro_seq++;
    m.recv_utime = ev.timestamp_us;
    m.yaw_rate_radps = g->yaw_rate_radps;
    m.delta_angle_rad = std::nan("");
    m.valid = true;
    m.temperature_c = std::nanf("");
    out.push_back({ev.timestamp_us, channels::kGyro, encode(m)});
  }

  void truthPose(const LogEvent& ev) {
    std::string why;
    const auto p = decodePoseXyt(ev.data, &why);
    if (!p) return bad(ev, why);
    truth.emplace_back(ev.timestamp_us, *p);
    out.push_back({ev.timestamp_us, channels::kGroundTruth, {}});  // filled below, in the start frame
  }

  void read(LogReader& reader) {
    LogEvent ev;
    while (reader.next(ev)) {
      ++st.events;
      if (ev.channel == robot.encoders_channel) {
        encoders(ev);
      } else if (ev.channel == robot.imu_channel) {
        imu(ev);
      } else if (!robot.truth_channel.empty() && ev.channel == robot.truth_channel) {
        truthPose(ev);
      } else {
        ++st.skipped[ev.channel];
      }
    }
    st.damage = reader.damageReport();
    st.stamps_held = enc_clock.mono.held() + imu_clock.mono.held() + imu_recv.held();
  }

  /// Truth in the start frame: the OptiTrack pose when the first encoder message arrived is the origin. The
  /// GROUND_TRUTH messages, and the truth's path, turn and end gap in st.
  std::vector<std::vector<uint8_t>> truthInStartFrame() {
    size_t origin = 0;
    while (origin + 1 < truth.size() && truth[origin + 1].first <= first_enc_us) ++origin;
    std::vector<std::vector<uint8_t>> truth_bytes;
    double yaw = 0.0, dist = 0.0, prev_theta = 0.0, px = 0.0, py = 0.0;
    int64_t tseq = 0, prev_t = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      const ForeignPose& o = truth[origin].second;
      const ForeignPose& p = truth[i].second;
      const double c = std::cos(o.theta_rad), s = std::sin(o.theta_rad);
      const double dx = p.x_m - o.x_m, dy = p.y_m - o.y_m;
      const double x = c * dx + s * dy, y = -s * dx + c * dy;
      double step = 0.0, dyaw = 0.0;
      if (i == 0) {
        yaw = std::remainder(p.theta_rad - o.theta_rad, 2 * kPi);
      } else {
        dyaw = std::remainder(p.theta_rad - prev_theta, 2 * kPi);
        yaw += dyaw;
        step = std::hypot(x - px, y - py);
        dist += step;
      }
      if (i == origin) dist = 0.0;  // distance counts from the start frame's instant
      const double dt = static_cast<double>(truth[i].first - prev_t) * 1e-6;
      truth_bytes.push_back(
          encode(import_detail::truthMessage(truth[i].first, tseq++, x, y, yaw, dist, i > 0 && dt > 0 ? step / dt : 0.0,
                                             i > 0 && dt > 0 ? dyaw / dt : 0.0)));
      prev_theta = p.theta_rad, px = x, py = y, prev_t = truth[i].first;
      if (i + 1 == truth.size()) {
        st.truth_length_m = dist;
        st.truth_turn_deg = yaw / kDegToRad;
        st.truth_gap_m = std::hypot(x, y);
      }
    }
    return truth_bytes;
  }
};

}  // namespace

Stats run(LogReader& reader, LogWriter& writer, const Robot& robot, const Options& opt) {
  LcmImport imp(robot);
  imp.read(reader);
  std::vector<std::vector<uint8_t>> truth_bytes = imp.truthInStartFrame();
  // In the input's order (its receive times are not always increasing: the Maebot's are not).
  size_t next_truth = 0;
  for (auto& o : imp.out) {
    if (o.channel == channels::kGroundTruth) o.bytes = std::move(truth_bytes[next_truth++]);
  }
  Stats& st = imp.st;
  session_info_t info = import_detail::fileSessionInfo(opt.scenario, robot.name, reader.path());
  info.closed = !imp.truth.empty() && st.truth_gap_m <= opt.closed_gap_m;
  info.direction = !info.closed ? 0 : st.truth_turn_deg < 0 ? 1 : -1;  // +1 clockwise
  info.path_length_m = st.truth_length_m;
  import_detail::writeSession(writer, info, imp.out, st.written);
  writer.close();
  return st;
}

std::string sessionYaml(const Robot& robot, const std::string& source_log) {
  SessionConfig cfg;
  cfg.estimator.wheels = robot.geometry;
  import_detail::setInputs(cfg, {"encoders", "gyro"});
  YAML::Node root;
  import_detail::setGeometry(root, cfg);
  config::setKey(root, "estimator.inputs", cfg);
  return config::emit(root, {"mocart session for a log imported by mocart-import from " + source_log,
                             "robot: " + robot.name + "; nominal geometry: " + robot.geometry_note,
                             "estimator.inputs: no mocap on this robot"});
}

std::string listUnknownLog(const std::string& log_path) {
  struct Ch {
    int64_t n = 0;
    uint64_t hash = 0;
    bool mixed = false;
  };
  std::map<std::string, Ch> chans;
  LogReader r(log_path);
  LogEvent ev;
  int64_t events = 0;
  while (r.next(ev)) {
    ++events;
    Ch& c = chans[ev.channel];
    const uint64_t h = ev.data.size() >= 8 ? be64(ev.data.data()) : 0;
    if (c.n > 0 && h != c.hash) c.mixed = true;
    c.hash = h;
    ++c.n;
  }
  std::ostringstream o;
  o << log_path << ": an LCM log of " << events << " events on " << chans.size()
    << " channels, none of which mocart-import knows (it reads MBOT_ENCODERS / MBOT_IMU / TRUE_POSE of the MBot 2017 "
       "and MAEBOT_ENCODERS / MAEBOT_IMU of the Maebot 2016; docs/real_data.md):\n";
  for (const auto& [name, c] : chans) {
    char b[64];
    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(c.hash));
    o << "  " << name << " " << c.n << " messages, fingerprint " << (c.mixed ? "mixed" : b) << "\n";
  }
  if (!r.damageReport().empty()) o << "  input damage: " << r.damageReport() << "\n";
  const bool ours = !chans.empty() &&
                    std::all_of(chans.begin(), chans.end(), [](const auto& c) { return channels::isMocart(c.first); });
  if (ours) o << "  every channel is mocart's own: this is already a mocart session log (run mocart-offline on it)\n";
  return o.str();
}

std::string report(const Stats& s) {
  std::ostringstream o;
  o << "robot " << s.robot << ": " << s.events << " events read\n";
  for (const auto& [c, n] : s.written) o << "  wrote " << c << " " << n << "\n";
  for (const auto& [c, n] : s.skipped) o << "  skipped " << c << " " << n << " (not imported)\n";
  for (const auto& [c, n] : s.undecodable) o << "  undecodable " << c << " " << n << "\n";
  for (const auto& r : s.reasons) o << "    first: " << r << "\n";
  o << "  clock: " << s.clock_rejected << " device times rejected, " << s.stamps_held
    << " stamps held, largest receive latency " << static_cast<double>(s.max_latency_us) / 1000.0 << " ms\n";
  if (s.truth_length_m > 0) {
    char b[160];
    std::snprintf(b, sizeof b, "  truth: path %.3f m, turn %.1f deg, end %.3f m from start\n", s.truth_length_m,
                  s.truth_turn_deg, s.truth_gap_m);
    o << b;
  }
  if (!s.damage.empty()) o << "  input damage: " << s.damage << "\n";
  if (!s.note.empty()) o << "  note: " << s.note << "\n";
  return o.str();
}

}  // namespace mocart::tools::import
