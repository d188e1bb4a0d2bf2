#include "golden.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/process.hpp"
#include "mocart/sim_events.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <iostream>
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

std::vector<std::string> fingerprint(const Session& s, const SessionConfig& cfg) {
  const sim::Scenario sc(scenarioFor(s.scenario, cfg), s.seed, 1700000000000000);
  std::map<std::string, ChannelPrint> prints;
  std::map<std::string, cart_pose_t> last_pose;
  int64_t now = 0;
  EstimatorNode node(cfg.estimator, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
    prints[ch].add(ch, now, b);
    if (methodByChannel(ch)) {
      if (auto m = decode<cart_pose_t>(b.data(), b.size())) last_pose[ch] = *m;
    }
  });
  for (const SimEvent& e : simEvents(sc, kSimAll, 1.0)) {
    now = e.utime;
    prints[e.channel].add(e.channel, e.utime, e.bytes);
    node.handle(e.channel, e.bytes.data(), e.bytes.size());
  }
  node.flush();

  const std::string id = s.scenario + " " + std::to_string(s.seed);
  std::vector<std::string> lines;
  for (const auto& [ch, p] : prints) lines.push_back(id + " channel " + ch + " " + p.text());
  for (const auto& [ch, m] : last_pose) {
    lines.push_back(id + " final " + ch + " t=" + std::to_string(m.utime) + " x=" + g17(m.x_m) + " y=" + g17(m.y_m) +
                    " yaw=" + g17(m.yaw_rad) + " d=" + g17(m.distance_m));
  }
  std::string counters = id + " counters";
  for (const auto& [k, v] : node.counters()) {
    if (v) counters += " " + k + "=" + std::to_string(v);
  }
  lines.push_back(counters);
  return lines;
}

std::string fingerprintAll(const std::vector<Session>& sessions, const SessionConfig& cfg, int threads,
                           const std::function<void(int done, int total)>& on_progress) {
  std::vector<std::vector<std::string>> out(sessions.size());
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
  std::string text;
  for (const auto& lines : out) {
    for (const auto& l : lines) text += l + "\n";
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

int writeOrCheck(const std::string& text, const std::string& check, const std::string& write) {
  if (!write.empty()) std::ofstream(write) << text;
  if (check.empty()) {
    if (write.empty()) std::cout << text;
    return kExitOk;
  }
  std::ifstream in(check);
  if (!in) throw InputError(check + ": cannot read");
  std::stringstream expected;
  expected << in.rdbuf();
  const std::string diff = compare(expected.str(), text);
  if (diff.empty()) {
    spdlog::info("golden fingerprint equal to {}", check);
    return kExitOk;
  }
  std::cout << diff;
  spdlog::error("golden fingerprint differs from {} (- committed, + now); explain the change, then --write", check);
  return kExitFailed;
}

}  // namespace mocart::golden
