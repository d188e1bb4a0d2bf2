#include "golden.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/process.hpp"
#include "mocart/sim_events.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace mocart::golden {

namespace {

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::string ChannelPrint::text() const {
  char hex[20];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash.h));
  return "n=" + std::to_string(count) + " fnv64=" + hex;
}

std::vector<Session> defaultSessions() {
  std::vector<Session> v{{"rectangle_cw", 1}};  // the main job's live session
  for (uint64_t i = 1; i <= 20; ++i) v.push_back({"straight_20m", 1000 + i});
  for (uint64_t i = 1; i <= 5; ++i) {
    v.push_back({"rectangle_cw", 2000 + i});
    v.push_back({"rectangle_ccw", 3000 + i});
  }
  v.push_back({"shuttle", 1});
  v.push_back({"straight_50m", 7});
  return v;
}

namespace {

/// One method's poses against the simulated truth at the same instants.
struct Track {
  bool along_only = false;  ///< a straight-paths-only method: its error is along the path (distance)
  int64_t poses = 0, valid = 0, matched = 0;
  double sum2 = 0, max = 0;
  cart_pose_t last{};
  bool has_last = false;
};

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "nan";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string valuesRow(const std::string& scenario, uint64_t seed, const std::string& method, const Track& t,
                      const std::map<int64_t, ground_truth_t>& truth) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double end = nan, heading = nan, truth_d = nan;
  if (t.has_last && !truth.empty()) {
    auto it = truth.upper_bound(t.last.utime);
    if (it != truth.begin()) {
      const ground_truth_t& g = std::prev(it)->second;
      end = t.along_only ? std::abs(t.last.distance_m - g.distance_m)
                         : std::hypot(t.last.x_m - g.x_m, t.last.y_m - g.y_m);
      if (!t.along_only) heading = (t.last.yaw_rad - g.yaw_rad) * 180.0 / 3.14159265358979323846;
      truth_d = g.distance_m;
    }
  }
  const double rms = t.matched ? std::sqrt(t.sum2 / static_cast<double>(t.matched)) : nan;
  return scenario + "," + std::to_string(seed) + "," + method + "," + std::to_string(t.poses) + "," +
         std::to_string(t.valid) + "," + fixed(rms, 4) + "," + fixed(t.matched ? t.max : nan, 4) + "," + fixed(end, 4) +
         "," + fixed(heading, 3) + "," + fixed(t.has_last ? t.last.distance_m : nan, 3) + "," + fixed(truth_d, 3);
}

}  // namespace

Print fingerprint(const Session& s, const SessionConfig& cfg) {
  const sim::Scenario sc(scenarioFor(s.scenario, cfg), s.seed, 1700000000000000);
  std::map<std::string, ChannelPrint> prints;
  std::map<std::string, Track> tracks;
  std::map<int64_t, ground_truth_t> truth;
  int64_t now = 0;
  EstimatorNode node(cfg.estimator, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
    prints[ch].add(ch, now, b);
    const MethodInfo* info = methodByChannel(ch);
    if (!info) return;
    const auto m = decode<cart_pose_t>(b.data(), b.size());
    if (!m) return;
    Track& t = tracks[ch];
    t.along_only = info->straight_paths_only;
    ++t.poses;
    t.last = *m;
    t.has_last = true;
    if (!m->valid) return;
    ++t.valid;
    const auto g = truth.find(m->utime);
    if (g == truth.end()) return;
    const double d = t.along_only ? std::abs(m->distance_m - g->second.distance_m)
                                  : std::hypot(m->x_m - g->second.x_m, m->y_m - g->second.y_m);
    ++t.matched;
    t.sum2 += d * d;
    t.max = std::max(t.max, d);
  });
  for (const SimEvent& e : simEvents(sc, kSimAll, 1.0)) {
    now = e.utime;
    prints[e.channel].add(e.channel, e.utime, e.bytes);
    if (e.channel == channels::kGroundTruth) {
      if (auto g = decode<ground_truth_t>(e.bytes.data(), e.bytes.size())) truth[g->utime] = *g;
    }
    node.handle(e.channel, e.bytes.data(), e.bytes.size());
  }
  node.flush();

  const std::string id = s.scenario + " " + std::to_string(s.seed);
  Print out;
  for (const auto& [ch, p] : prints) out.lines.push_back(id + " channel " + ch + " " + p.text());
  for (const auto& [ch, t] : tracks) {
    const cart_pose_t& m = t.last;
    out.lines.push_back(id + " final " + ch + " t=" + std::to_string(m.utime) + " x=" + g17(m.x_m) +
                        " y=" + g17(m.y_m) + " yaw=" + g17(m.yaw_rad) + " d=" + g17(m.distance_m));
    const MethodInfo* info = methodByChannel(ch);
    out.values.push_back(valuesRow(s.scenario, s.seed, info ? info->name : ch, t, truth));
  }
  std::string counters = id + " counters";
  for (const auto& [k, v] : node.counters()) {
    if (v) counters += " " + k + "=" + std::to_string(v);
  }
  out.lines.push_back(counters);
  return out;
}

PrintText fingerprintAll(const std::vector<Session>& sessions, const SessionConfig& cfg, int threads,
                         const std::function<void(int done, int total)>& on_progress) {
  std::vector<Print> out(sessions.size());
  std::atomic<size_t> next{0};
  std::mutex progress_mutex;
  int done = 0;
  auto work = [&] {
    for (size_t i = next++; i < sessions.size(); i = next++) {
      out[i] = fingerprint(sessions[i], cfg);
      if (on_progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        on_progress(++done, static_cast<int>(sessions.size()));
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  PrintText text;
  text.values = std::string(kValuesHeader) + "\n";
  for (const auto& p : out) {
    for (const auto& l : p.lines) text.lines += l + "\n";
    for (const auto& v : p.values) text.values += v + "\n";
  }
  return text;
}

std::string compare(const std::string& expected, const std::string& actual) {
  auto lines = [](const std::string& t) {
    std::vector<std::string> v;
    std::istringstream in(t);
    for (std::string l; std::getline(in, l);) {
      if (!l.empty() && l[0] != '#') v.push_back(l);
    }
    return v;
  };
  const auto e = lines(expected), a = lines(actual);
  const std::set<std::string> es(e.begin(), e.end()), as(a.begin(), a.end());
  std::string diff;
  for (const auto& l : e) {
    if (!as.count(l)) diff += "- " + l + "\n";
  }
  for (const auto& l : a) {
    if (!es.count(l)) diff += "+ " + l + "\n";
  }
  return diff;
}

namespace {

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> v;
  std::string f;
  std::istringstream in(line);
  while (std::getline(in, f, ',')) v.push_back(f);
  return v;
}

/// Rows keyed by their first three fields (scenario, seed, method).
std::map<std::string, std::vector<std::string>> rowsOf(const std::string& text, std::vector<std::string>& header) {
  std::map<std::string, std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (l.empty()) continue;
    auto f = splitCsv(l);
    if (header.empty()) {
      header = f;
      continue;
    }
    if (f.size() < 3) continue;
    rows[f[0] + " " + f[1] + " " + f[2]] = f;
  }
  return rows;
}

}  // namespace

std::string compareValues(const std::string& expected, const std::string& actual) {
  std::vector<std::string> he, ha;
  const auto e = rowsOf(expected, he), a = rowsOf(actual, ha);
  std::string out;
  char buf[256];
  for (const auto& [key, row] : e) {
    const auto it = a.find(key);
    if (it == a.end()) {
      out += key + ": only in the committed values\n";
      continue;
    }
    for (size_t c = 3; c < row.size() && c < it->second.size() && c < ha.size(); ++c) {
      if (row[c] == it->second[c]) continue;
      const double was = std::strtod(row[c].c_str(), nullptr), now = std::strtod(it->second[c].c_str(), nullptr);
      std::snprintf(buf, sizeof buf, "%-32s %-16s %12s -> %12s  (%+.4g)\n", key.c_str(), ha[c].c_str(), row[c].c_str(),
                    it->second[c].c_str(), now - was);
      out += buf;
    }
  }
  for (const auto& [key, row] : a) {
    if (!e.count(key)) out += key + ": new\n";
  }
  return out;
}

namespace {

/// The committed file's text. Throws InputError if it cannot be read.
std::string committed(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

int writeOrCheckValues(const std::string& values, const std::string& path, bool write) {
  if (write) {
    std::ofstream(path) << values;
    return kExitOk;
  }
  const std::string expected = committed(path);
  const std::string diff = compareValues(expected, values);
  if (diff.empty() && expected == values) return kExitOk;
  std::cout << "values that changed (committed -> now):\n" << (diff.empty() ? "(the header or row order)\n" : diff);
  spdlog::error("golden values differ from {}", path);
  return kExitFailed;
}

int writeOrCheck(const std::string& text, const std::string& check, const std::string& write) {
  if (!write.empty()) std::ofstream(write) << text;
  if (check.empty()) {
    if (write.empty()) std::cout << text;
    return kExitOk;
  }
  const std::string diff = compare(committed(check), text);
  if (diff.empty()) {
    spdlog::info("golden fingerprint equal to {}", check);
    return kExitOk;
  }
  std::cout << diff;
  spdlog::error("golden fingerprint differs from {} (- committed, + now); explain the change, then --write", check);
  return kExitFailed;
}

}  // namespace mocart::golden
