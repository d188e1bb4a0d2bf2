// mocart-import for ROS 1 bags: the dump of mocart_rosbag_dump.py (text lines) into a mocart session. See import.hpp
// and docs/real_data.md "The Husky bag".
#include "mocart/analysis/metrics.hpp"
#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/config_table.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/clock_sync.hpp"
#include "mocart/core/geometry.hpp"
#include "mocart/io/import.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include "import_write.hpp"

#include <mocart/encoders_t.hpp>
#include <mocart/ground_truth_t.hpp>
#include <mocart/gyro_t.hpp>
#include <mocart/session_info_t.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <istream>
#include <limits>
#include <sstream>

#include <sys/wait.h>

namespace mocart::tools::import {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Rec {
  int64_t order;     // line order (the bag's time order)
  int64_t recv_ns;   // bag receive time
  int64_t stamp_ns;  // header.stamp
  std::vector<double> v;
};

int64_t us(int64_t ns) { return ns >= 0 ? ns / 1000 : -((-ns + 999) / 1000); }

struct BagEventOut {
  int64_t log_us, order;
  const char* channel;
  std::vector<uint8_t> bytes;
};

}  // namespace

bool isRosBag(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char magic[13] = {};
  f.read(magic, 12);
  return f.gcount() == 12 && std::memcmp(magic, "#ROSBAG V2.0", 12) == 0;
}

void toEastNorth(double lat_deg, double lon_deg, double lat0_deg, double lon0_deg, double* east_m, double* north_m) {
  // WGS84: the radii of curvature at the origin (meridian M, prime vertical N).
  constexpr double a = 6378137.0, e2 = 6.69437999014e-3;
  const double lat0 = lat0_deg * kPi / 180.0, s = std::sin(lat0);
  const double w = std::sqrt(1.0 - e2 * s * s);
  const double n = a / w, m = a * (1.0 - e2) / (w * w * w);
  *east_m = (lon_deg - lon0_deg) * kPi / 180.0 * n * std::cos(lat0);
  *north_m = (lat_deg - lat0_deg) * kPi / 180.0 * m;
}

std::string dumpBag(const std::string& python, const std::string& script, const std::string& bag,
                    const BagOptions& opt) {
  auto q = [](const std::string& a) {
    std::string o = "'";
    for (char c : a) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return o + "'";
  };
  const std::string cmd = q(python) + " " + q(script) + " " + q(bag) + " --imu " + q(opt.imu_topic) + " --odom " +
                          q(opt.odom_topic) + " --fix " + q(opt.fix_topic);
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) throw InputError(bag + ": cannot run " + python);
  std::string out;
  char buf[1 << 16];
  size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = ::pclose(p);
  if (status != 0) {
    throw InputError(bag + ": the bag reader (" + python + " " + script + ") failed with status " +
                     std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + " (its message is above)");
  }
  return out;
}

namespace {

/// The dump's records of the three topics wanted.
struct BagRecords {
  std::vector<Rec> imu, odom, fix;
};

/// The dump's lines: T (a topic, its type and count), E (a message rosbags could not read), D (the end), I, O, F
/// (an IMU, odometry or fix record). InputError for a malformed line or a dump without its D line.
BagRecords parseDump(std::istream& dump, BagStats& st, const std::string& source) {
  BagRecords recs;
  std::string line;
  int64_t lineno = 0;
  auto bad = [&](const std::string& what) {
    throw InputError(source + ": bag dump line " + std::to_string(lineno) + ": " + what + " (\"" + line.substr(0, 80) +
                     "\")");
  };
  while (std::getline(dump, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::istringstream in(line);
    std::string kind;
    in >> kind;
    if (kind == "T") {
      std::string topic, type;
      int64_t n = -1;
      if (!(in >> topic >> type >> n)) bad("expected T topic type count");
      st.topics[topic] = {type, n};
    } else if (kind == "E") {
      std::string topic;
      in >> topic;
      ++st.undecodable[topic];
    } else if (kind == "D") {
      st.complete = true;
    } else if (kind == "I" || kind == "O" || kind == "F") {
      const size_t want = kind == "I" ? 3 : kind == "O" ? 8 : 5;
      Rec r{lineno, 0, 0, {}};
      int64_t seq = 0;
      if (!(in >> r.recv_ns >> r.stamp_ns >> seq)) bad("expected receive time, header stamp and seq");
      double x = 0;
      while (in >> x) r.v.push_back(x);
      if (r.v.size() != want) bad("expected " + std::to_string(want) + " numbers after the seq");
      (kind == "I" ? recs.imu : kind == "O" ? recs.odom : recs.fix).push_back(std::move(r));
    } else {
      bad("unknown record kind");
    }
  }
  if (!st.complete) throw InputError(source + ": the bag dump ended early (no D line): the reader failed");
  return recs;
}

/// Leaves out the messages stamped before BagOptions::from_s after the bag's first receive time.
void dropBeforeFrom(BagRecords& recs, const BagOptions& opt, BagStats& st) {
  if (!(opt.from_s > 0)) return;
  int64_t first = std::numeric_limits<int64_t>::max();
  for (const auto* v : {&recs.imu, &recs.odom, &recs.fix}) {
    if (!v->empty()) first = std::min(first, v->front().recv_ns);
  }
  const int64_t from = first + static_cast<int64_t>(std::llround(opt.from_s * 1e9));
  for (auto* v : {&recs.imu, &recs.odom, &recs.fix}) {
    const auto keep = std::stable_partition(v->begin(), v->end(), [&](const Rec& r) { return r.stamp_ns >= from; });
    st.before_from += static_cast<int64_t>(v->end() - keep);
    v->erase(keep, v->end());
  }
}

/// What the conversion writes, and each topic's receive - stamp lags (imu, odom, fix), ms.
struct BagOut {
  std::vector<BagEventOut> out;
  std::vector<double> lag[3];
  int64_t held = 0;
};

/// Encoders: a virtual encoder whose cumulative counts are the odometry's increments (forward step along the
/// midpoint heading, heading change), split over two wheels of the virtual track.
void odometryToEncoders(const std::vector<Rec>& odom, const BagOptions& opt, BagStats& st, BagOut& o) {
  const WheelGeometry& g = opt.virtual_wheels;
  const double m_per_count = kPi * g.left_diameter_m / g.counts_per_rev;
  MonotonicStamps enc_mono;
  double yaw_prev = 0, left = 0, right = 0, yaw0 = 0;
  for (size_t k = 0; k < odom.size(); ++k) {
    const Rec& r = odom[k];
    const double qx = r.v[2], qy = r.v[3], qz = r.v[4], qw = r.v[5];
    double yaw = std::atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz));
    if (k == 0) {
      yaw0 = yaw;
    } else {
      yaw = yaw_prev + std::remainder(yaw - yaw_prev, 2 * kPi);  // unwrapped
      const double dx = r.v[0] - odom[k - 1].v[0], dy = r.v[1] - odom[k - 1].v[1];
      const double dyaw = yaw - yaw_prev, mid = yaw_prev + 0.5 * dyaw;
      const double ds = dx * std::cos(mid) + dy * std::sin(mid);
      const double lateral = -dx * std::sin(mid) + dy * std::cos(mid);
      st.odom_path_m += std::hypot(dx, dy);
      st.odom_lateral_max_m = std::max(st.odom_lateral_max_m, std::abs(lateral));
      if (ds < 0) st.odom_backward_m -= ds;
      left += ds - 0.5 * dyaw * g.separation_m;
      right += ds + 0.5 * dyaw * g.separation_m;
    }
    yaw_prev = yaw;
    encoders_t m{};
    m.device_utime = us(r.stamp_ns);
    m.utime = enc_mono.next(m.device_utime);
    m.seq = static_cast<int64_t>(k);
    m.recv_utime = us(r.recv_ns);
    m.left_count = std::llround(left / m_per_count);
    m.right_count = std::llround(right / m_per_count);
    m.flags = 0;
    o.out.push_back({m.recv_utime, r.order, channels::kEncoders, encode(m)});
    o.lag[1].push_back(static_cast<double>(r.recv_ns - r.stamp_ns) * 1e-6);
  }
  st.odom_turn_deg = (yaw_prev - yaw0) * 180.0 / kPi;
  o.held += enc_mono.held();
}

/// Gyro: one component of angular_velocity as the yaw rate; the interval from the header stamps.
void imuToGyro(const std::vector<Rec>& imu, const BagOptions& opt, BagStats& st, BagOut& o) {
  MonotonicStamps gyro_mono;
  for (size_t k = 0; k < imu.size(); ++k) {
    const Rec& r = imu[k];
    gyro_t m{};
    m.device_utime = us(r.stamp_ns);
    m.utime = gyro_mono.next(m.device_utime);
    m.seq = static_cast<int64_t>(k);
    m.recv_utime = us(r.recv_ns);
    m.yaw_rate_radps = opt.imu_yaw_sign * r.v[static_cast<size_t>(opt.imu_yaw_axis)];
    m.delta_angle_rad = kNaN;
    m.dt_s = k == 0 ? (imu.size() > 1 ? static_cast<double>(imu[1].stamp_ns - r.stamp_ns) * 1e-9 : 0.0)
                    : static_cast<double>(r.stamp_ns - imu[k - 1].stamp_ns) * 1e-9;
    m.valid = std::isfinite(m.yaw_rate_radps);
    m.temperature_c = std::nanf("");
    if (k > 0) st.gyro_turn_deg += m.yaw_rate_radps * m.dt_s * 180.0 / kPi;
    o.out.push_back({m.recv_utime, r.order, channels::kGyro, encode(m)});
    o.lag[0].push_back(static_cast<double>(r.recv_ns - r.stamp_ns) * 1e-6);
  }
  o.held += gyro_mono.held();
}

/// The fixes' east/north from the first fix, and the origin: the GPS position at t0_ns (the first odometry stamp,
/// the estimator's start), interpolated between the fixes around it, else the nearest.
std::pair<double, double> gpsOrigin(const std::vector<const Rec*>& fixes, int64_t t0_ns,
                                    std::vector<std::pair<double, double>>& en) {
  if (fixes.empty()) return {0.0, 0.0};
  const double lat0 = fixes[0]->v[1], lon0 = fixes[0]->v[2];
  for (const Rec* r : fixes) {
    double e = 0, n = 0;
    toEastNorth(r->v[1], r->v[2], lat0, lon0, &e, &n);
    en.emplace_back(e, n);
  }
  size_t j = 0;
  while (j + 1 < fixes.size() && fixes[j + 1]->stamp_ns <= t0_ns) ++j;
  if (j + 1 < fixes.size() && fixes[j]->stamp_ns <= t0_ns) {
    const double a = static_cast<double>(t0_ns - fixes[j]->stamp_ns) /
                     static_cast<double>(fixes[j + 1]->stamp_ns - fixes[j]->stamp_ns);
    return {en[j].first + a * (en[j + 1].first - en[j].first), en[j].second + a * (en[j + 1].second - en[j].second)};
  }
  return en[j];  // the stamp is outside the fixes: the nearest one
}

/// GPS: east/north translated so that the origin is the GPS position at the first odometry stamp; no heading (yaw
/// NaN): the reference says where, not which way. distance_m is the path summed over fixes gps_path_step_s apart.
void fixesToTruth(const std::vector<Rec>& fix, int64_t t0_ns, const BagOptions& opt, BagStats& st, BagOut& o) {
  std::vector<const Rec*> fixes;
  for (const Rec& r : fix) {
    if (r.v[0] < 0) {
      ++st.no_fix;
      continue;
    }
    fixes.push_back(&r);
    o.lag[2].push_back(static_cast<double>(r.recv_ns - r.stamp_ns) * 1e-6);
  }
  std::vector<std::pair<double, double>> en;
  const auto [east0, north0] = gpsOrigin(fixes, t0_ns, en);
  MonotonicStamps truth_mono;
  double dist = 0, px = 0, py = 0, anchor_dist = 0;
  size_t anchor = 0;
  for (size_t k = 0; k < fixes.size(); ++k) {
    const double x = en[k].first - east0, y = en[k].second - north0;
    if (k > 0) {
      st.gps_path_all_m += std::hypot(x - px, y - py);
      const double dt_anchor = static_cast<double>(fixes[k]->stamp_ns - fixes[anchor]->stamp_ns) * 1e-9;
      const double from_anchor = std::hypot(x - (en[anchor].first - east0), y - (en[anchor].second - north0));
      dist = anchor_dist + from_anchor;
      if (dt_anchor >= opt.gps_path_step_s - 1e-3) anchor = k, anchor_dist = dist;
    }
    const ground_truth_t m = import_detail::truthMessage(truth_mono.next(us(fixes[k]->stamp_ns)),
                                                         static_cast<int64_t>(k), x, y, kNaN, dist, kNaN, kNaN);
    o.out.push_back({us(fixes[k]->recv_ns), fixes[k]->order, channels::kGroundTruth, encode(m)});
    px = x, py = y;
  }
  st.gps_path_m = dist;  // the last fix's distance_m
  st.gps_gap_m =
      fixes.empty() ? 0.0 : std::hypot(en.back().first - en.front().first, en.back().second - en.front().second);
  o.held += truth_mono.held();
}

}  // namespace

BagStats importBagDump(std::istream& dump, LogWriter& writer, const BagOptions& opt, const std::string& source) {
  BagStats st;
  BagRecords recs = parseDump(dump, st, source);
  dropBeforeFrom(recs, opt, st);
  if (!st.topics.count(opt.odom_topic) || recs.odom.size() < 2) {
    throw InputError(source + ": topic " + opt.odom_topic +
                     " (nav_msgs/Odometry) is missing or has fewer than 2 messages: nothing to carry the distance");
  }
  BagOut o;
  odometryToEncoders(recs.odom, opt, st, o);
  imuToGyro(recs.imu, opt, st, o);
  fixesToTruth(recs.fix, recs.odom.front().stamp_ns, opt, st, o);
  for (int i = 0; i < 3; ++i) st.stamp_lag_median_ms[i] = median(o.lag[i]);
  st.stamps_held = o.held;

  // In the bag's order (its receive times); a stable sort keeps equal times in line order.
  std::stable_sort(o.out.begin(), o.out.end(),
                   [](const BagEventOut& a, const BagEventOut& b) { return a.order < b.order; });
  session_info_t info = import_detail::fileSessionInfo(opt.scenario, "rosbag", source);
  info.path_length_m = st.gps_path_m;  // open: the GPS says where the robot ended, not a protocol's loop
  import_detail::writeSession(writer, info, o.out, st.written);
  writer.close();
  return st;
}

std::string bagSessionYaml(const BagOptions& opt, const std::string& source) {
  const WheelGeometry& g = opt.virtual_wheels;
  SessionConfig cfg;
  cfg.estimator.wheels = g;
  import_detail::setInputs(cfg, {"encoders", "gyro"});
  YAML::Node root;
  import_detail::setGeometry(root, cfg);
  config::setKey(root, "estimator.inputs", cfg);
  char mm[40];
  std::snprintf(mm, sizeof mm, "%.3g", kPi * g.left_diameter_m / g.counts_per_rev * 1e3);
  return config::emit(root, {"mocart session for the ROS 1 bag " + source + ", imported by mocart-import",
                             "ENCODERS are a virtual encoder made from " + opt.odom_topic +
                                 " (integrated wheel odometry, no raw ticks):",
                             "its cumulative counts carry the odometry's forward steps and heading changes with the "
                             "geometry",
                             std::string("below (") + mm +
                                 " mm per count), so the odom method re-integrates the "
                                 "robot's own odometry.",
                             "estimator.inputs: no mocap on this robot"});
}

std::string bagReport(const BagStats& s, const BagOptions& opt) {
  std::ostringstream o;
  char b[400];
  o << "ROS 1 bag: " << s.topics.size() << " topics\n";
  for (const auto& [topic, tc] : s.topics) {
    const bool used = topic == opt.imu_topic || topic == opt.odom_topic || topic == opt.fix_topic;
    o << "  " << (used ? "imported " : "skipped  ") << topic << " " << tc.first << " " << tc.second
      << (used ? "" : " (not imported)") << "\n";
  }
  for (const auto& [c, n] : s.written) o << "  wrote " << c << " " << n << "\n";
  for (const auto& [t, n] : s.undecodable) o << "  undecodable " << t << " " << n << " (rosbags could not read them)\n";
  if (s.before_from) o << "  before --from-s " << opt.from_s << " s: " << s.before_from << " messages left out\n";
  if (s.no_fix) o << "  GPS without a fix (status -1): " << s.no_fix << " skipped\n";
  std::snprintf(
      b, sizeof b,
      "  odometry: path %.3f m, turn %+.1f deg, %.3f m backwards, largest sideways step %.2g m\n"
      "  gyro (angular_velocity %c, sign %+g): integrated %+.1f deg (bias included)\n"
      "  GPS: path %.3f m (fixes %.0f s apart; %.3f m fix to fix), end %.3f m from its start\n"
      "  stamps: header.stamp used; receive - stamp median imu %.2f ms, odom %.2f ms, fix %.2f ms; %lld held\n",
      s.odom_path_m, s.odom_turn_deg, s.odom_backward_m, s.odom_lateral_max_m, "xyz"[opt.imu_yaw_axis],
      opt.imu_yaw_sign, s.gyro_turn_deg, s.gps_path_m, opt.gps_path_step_s, s.gps_path_all_m, s.gps_gap_m,
      s.stamp_lag_median_ms[0], s.stamp_lag_median_ms[1], s.stamp_lag_median_ms[2],
      static_cast<long long>(s.stamps_held));
  o << b;
  if (s.odom_turn_deg * s.gyro_turn_deg < 0) {
    o << "  WARNING: the gyro turns the other way from the odometry: check --imu-yaw-axis / --imu-yaw-sign\n";
  }
  return o.str();
}

}  // namespace mocart::tools::import
