#include "mocart/process.hpp"

#include "mocart/channels.hpp"
#include "mocart/clock_ping.hpp"
#include "mocart/config.hpp"
#include "mocart/core/clock_sync.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <mocart/status_t.hpp>

#include <sys/resource.h>
#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace mocart {

namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void onStopSignal(int) { g_stop = 1; }
}  // namespace

void installStopHandler() {
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}
bool stopRequested() { return g_stop != 0; }
void requestStop() { g_stop = 1; }

namespace {
int64_t readClock(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}
// The host clock: CLOCK_MONOTONIC plus an epoch offset taken from the wall clock at the first call, then slewed
// toward the wall clock at most 500 ppm (core's HostClockSlew), so a step of the wall clock never reorders stamps.
struct HostClock {
  std::mutex m;
  HostClockSlew slew{5e-4, 100000};
};
HostClock& hostClock() {
  static HostClock c;
  return c;
}
}  // namespace

int64_t clockSkewUs() {
  static const int64_t skew = [] {
    const char* v = std::getenv("MOCART_CLOCK_SKEW_US");
    if (!v || !*v) return int64_t{0};
    char* end = nullptr;
    const long long x = std::strtoll(v, &end, 10);
    return (end && *end == 0) ? static_cast<int64_t>(x) : int64_t{0};
  }();
  return skew;
}

int64_t wallUtime() { return readClock(CLOCK_REALTIME) + clockSkewUs(); }

int64_t monotonicUtime() { return readClock(CLOCK_MONOTONIC); }

int64_t nowUtime() {
  HostClock& c = hostClock();
  std::lock_guard<std::mutex> lock(c.m);
  return c.slew.now(monotonicUtime(), [] { return wallUtime(); });
}

bool sleepUntil(int64_t utime) {
  for (;;) {
    if (stopRequested()) return false;
    const int64_t left = utime - nowUtime();
    if (left <= 0) return true;
    std::this_thread::sleep_for(std::chrono::microseconds(std::min<int64_t>(left, 50000)));
  }
}

bool sleepUntilWall(int64_t utime) {
  for (;;) {
    if (stopRequested()) return false;
    const int64_t left = utime - wallUtime();
    if (left <= 0) return true;
    std::this_thread::sleep_for(std::chrono::microseconds(std::min<int64_t>(left, 50000)));
  }
}

namespace {
std::mutex bus_urls_mutex;
std::map<const lcm::LCM*, std::string>& busUrls() {
  static std::map<const lcm::LCM*, std::string> m;
  return m;
}
}  // namespace

std::unique_ptr<lcm::LCM> openBus(const std::string& url) {
  auto bus = std::make_unique<lcm::LCM>(url);
  if (!bus->good()) {
    throw std::runtime_error("cannot start LCM on '" + (url.empty() ? std::string("(default)") : url) +
                             "': is there a multicast route? (ip route add 224.0.0.0/4 dev lo)");
  }
  std::lock_guard<std::mutex> lock(bus_urls_mutex);
  busUrls()[bus.get()] = url;
  return bus;
}

bool busUrl(const lcm::LCM* bus, std::string& url) {
  std::lock_guard<std::mutex> lock(bus_urls_mutex);
  const auto it = busUrls().find(bus);
  if (it == busUrls().end()) return false;
  url = it->second;
  return true;
}

int guardedMain(const std::function<int()>& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    spdlog::error("bad configuration: {}", e.what());
    return kExitUsage;
  } catch (const InputError& e) {
    spdlog::error("bad input: {}", e.what());
    return kExitInput;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitFailed;
  }
}

namespace {
// The process's start for cpuUsage()'s wall time: taken during static initialisation, before main.
const int64_t g_process_start_us = monotonicUtime();
int64_t timevalUs(const timeval& t) { return static_cast<int64_t>(t.tv_sec) * 1000000 + t.tv_usec; }
}  // namespace

double CpuUsage::percentOfOneCore() const {
  return wall_us > 0 ? 100.0 * static_cast<double>(user_us + sys_us) / static_cast<double>(wall_us) : 0.0;
}

CpuUsage cpuUsage() {
  rusage r{};
  getrusage(RUSAGE_SELF, &r);
  CpuUsage u;
  u.user_us = timevalUs(r.ru_utime);
  u.sys_us = timevalUs(r.ru_stime);
  u.wall_us = monotonicUtime() - g_process_start_us;
  return u;
}

std::string formatCpuUsage(const CpuUsage& u) {
  char s[128];
  std::snprintf(s, sizeof(s), "cpu: user %.3f s, sys %.3f s, wall %.3f s, %.2f %% of one core",
                static_cast<double>(u.user_us) * 1e-6, static_cast<double>(u.sys_us) * 1e-6,
                static_cast<double>(u.wall_us) * 1e-6, u.percentOfOneCore());
  return s;
}

void logCpuUsage() { spdlog::info("{}", formatCpuUsage(cpuUsage())); }

void setupLogging(const std::string& process_name) {
  auto logger = spdlog::stderr_color_mt(process_name);
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  if (const char* lvl = std::getenv("MOCART_LOG_LEVEL")) spdlog::set_level(spdlog::level::from_str(lvl));
}

std::string processName(const std::string& program) {
  if (const char* n = std::getenv("MOCART_PROCESS_NAME"); n && *n) return n;
  return program.rfind("mocart-", 0) == 0 ? program.substr(7) : program;
}

namespace {
std::string startsPath(const std::string& name) {
  const char* dir = std::getenv("MOCART_STATE_DIR");
  return dir && *dir ? std::string(dir) + "/" + name + ".starts" : std::string();
}
}  // namespace

int64_t startsSoFar(const std::string& name) {
  const std::string path = startsPath(name);
  if (path.empty()) return 0;
  int64_t starts = 0;
  std::ifstream in(path);
  if (!(in >> starts) || starts < 0) starts = 0;
  return starts;
}

void writeStarts(const std::string& name, int64_t starts) {
  const std::string path = startsPath(name);
  if (path.empty()) return;
  const std::string tmp = path + ".tmp." + std::to_string(getpid());
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << starts << "\n";
    out.flush();
    if (!out) {
      spdlog::warn("cannot write {}: restarts are not counted", tmp);
      return;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    spdlog::warn("cannot rename {} to {}: {}", tmp, path, ec.message());
    std::filesystem::remove(tmp, ec);
  }
}

int64_t countStart(const std::string& name) {
  const int64_t starts = startsSoFar(name);
  writeStarts(name, starts + 1);
  return starts;
}

StatusReporter::StatusReporter(lcm::LCM* bus, std::string process)
    : bus_(bus), process_(std::move(process)), start_us_(nowUtime()), started_utime_(wallUtime()) {
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  host_ = host;
  name_ = processName(process_);
  channel_ = channels::statusChannel(name_);
  // Counted (written) after the first STATUS, not here: a rename can wait on the file system's journal for a while
  // on a busy disk, and a restarted process is seen again by its first STATUS (docs/cart.md, Restarts).
  restarts_ = startsSoFar(name_);
  if (restarts_ > 0) spdlog::warn("restarted ({} start(s) before this one in this session)", restarts_);
}

StatusReporter::~StatusReporter() = default;

namespace {
// 1 Hz, with 50 ms of slack: a caller on a 1 s timer of its own (the recorder's --status-s) otherwise skipped every
// period that came a little early, and its STATUS ran at ~0.7 Hz (seen by mocart-top).
constexpr int64_t kStatusPeriodUs = 950000;
}  // namespace

bool StatusReporter::due() const { return nowUtime() - last_us_ >= kStatusPeriodUs; }

void StatusReporter::tick(bool force) {
  const int64_t now = nowUtime();
  if (!force && now - last_us_ < kStatusPeriodUs) return;
  last_us_ = now;
  ClockEstimate clock;
  if (pinger_) clock = pinger_->estimate();
  counters_["restarts"] = restarts_;
  counters_["started_utime"] = started_utime_;
  counters_["clock_offset_us"] = clock.offset_us;
  counters_["clock_rtt_us"] = clock.rtt_us;
  counters_["clock_samples"] = clock.samples;
  counters_["clock_pings"] = clock.pings;
  if (clock_reference_) counters_["clock_reference"] = 1;
  status_t m;
  m.utime = wallUtime();  // when this report was made, on the wall clock
  m.process = process_;
  m.host = host_;
  m.pid = static_cast<int32_t>(getpid());
  m.state = (restarts_ > 0 && published_ == 0) ? std::string("restarted") : state_;
  m.messages_in = in_;
  m.messages_out = out_;
  m.errors = errors_;
  m.drops = drops_;
  m.seq_gaps = gaps_;
  for (const auto& [k, v] : counters_) {
    m.counter_names.push_back(k);
    m.counter_values.push_back(v);
  }
  m.num_counters = static_cast<int32_t>(m.counter_names.size());
  if (bus_) bus_->publish(channel_, &m);
  if (published_++ == 0) writeStarts(name_, restarts_ + 1);
  // The pinger (its own bus, a thread, LCM's self-test) after the first STATUS, not before it: a restarted process's
  // first STATUS is how soon it is seen again (docs/cart.md, Restarts), and a new pinger has no estimate to give yet.
  if (!pinger_tried_ && !clock_reference_ && bus_) startPinger();
}

void StatusReporter::startPinger() {
  pinger_tried_ = true;
  std::string url;
  const char* ping = std::getenv("MOCART_CLOCK_PING");  // diagnostic: "0" turns the pinger off
  const bool off = ping && std::string(ping) == "0";
  if (off || !busUrl(bus_, url) || url.rfind("memq", 0) == 0) return;
  try {
    pinger_ = std::make_unique<ClockPinger>(url, channel_.substr(7), host_);
  } catch (const std::exception& e) {
    spdlog::warn("no clock agreement: {}", e.what());
  }
}

std::string StatusReporter::summary() const {
  std::string s = "in=" + std::to_string(in_) + " out=" + std::to_string(out_) + " errors=" + std::to_string(errors_) +
                  " drops=" + std::to_string(drops_) + " seq_gaps=" + std::to_string(gaps_);
  for (const auto& [k, v] : counters_) s += " " + k + "=" + std::to_string(v);
  return s;
}

}  // namespace mocart
