#include "mocart/respawn/policy.hpp"

#include <cstdlib>
#include <vector>

namespace mocart::respawn {

std::optional<Restart> parseRestart(const std::string& s) {
  if (s == "always") return Restart::kAlways;
  if (s == "unexpected") return Restart::kUnexpected;
  if (s == "never") return Restart::kNever;
  return std::nullopt;
}

int shellStatus(const ChildExit& e) { return e.signaled ? 128 + e.signal : e.code; }

std::string signalName(int signal) {
  // Linux's numbers (x86, ARM): the seam keeps <csignal> out of this file, and the names are only for reading.
  static const std::map<int, const char*> kNames = {{1, "SIGHUP"},   {2, "SIGINT"},   {3, "SIGQUIT"},  {4, "SIGILL"},
                                                    {5, "SIGTRAP"},  {6, "SIGABRT"},  {7, "SIGBUS"},   {8, "SIGFPE"},
                                                    {9, "SIGKILL"},  {10, "SIGUSR1"}, {11, "SIGSEGV"}, {12, "SIGUSR2"},
                                                    {13, "SIGPIPE"}, {14, "SIGALRM"}, {15, "SIGTERM"}};
  const auto it = kNames.find(signal);
  return it != kNames.end() ? it->second : "SIG" + std::to_string(signal);
}

Policy::Policy(Restart restart, CrashLoop limit) : restart_(restart), limit_(limit) {}

Action Policy::onExit(const ChildExit& e, int64_t mono_us) {
  const bool clean = !e.signaled && e.code == 0;
  if (restart_ == Restart::kNever || (restart_ == Restart::kUnexpected && clean)) return Action::kExit;
  const auto window_us = static_cast<int64_t>(limit_.window_s * 1e6);
  while (!exits_.empty() && mono_us - exits_.front() >= window_us) exits_.pop_front();
  exits_.push_back(mono_us);
  return exitsInWindow() >= limit_.exits ? Action::kHoldBack : Action::kRespawn;
}

double Policy::windowSpanS() const {
  return exits_.size() < 2 ? 0.0 : static_cast<double>(exits_.back() - exits_.front()) / 1e6;
}

namespace {
// Days since 1970-01-01 to a proleptic Gregorian date (H. Hinnant's civil_from_days): no time zone, no libc.
void civilFromDays(int64_t z, int64_t& y, unsigned& m, unsigned& d) {
  z += 719468;
  const int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const auto doe = static_cast<unsigned>(z - era * 146097);
  const unsigned yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const unsigned mp = (5 * doy + 2) / 153;
  d = doy - (153 * mp + 2) / 5 + 1;
  m = mp < 10 ? mp + 3 : mp - 9;
  y = static_cast<int64_t>(yoe) + era * 400 + (m <= 2 ? 1 : 0);
}

std::string pad(int64_t v, int width) {
  std::string s = std::to_string(v);
  return std::string(s.size() < static_cast<size_t>(width) ? width - s.size() : 0, '0') + s;
}

std::string fixed3(double v) {
  const auto ms = static_cast<int64_t>(v * 1000.0 + (v >= 0 ? 0.5 : -0.5));
  const int64_t a = ms < 0 ? -ms : ms;
  return (ms < 0 ? "-" : "") + std::to_string(a / 1000) + "." + pad(a % 1000, 3);
}

std::string head(const char* what, int64_t utime) {
  return std::string("respawn: ") + what + " " + isoUtc(utime) + " utime=" + std::to_string(utime);
}
}  // namespace

std::string isoUtc(int64_t utime) {
  int64_t secs = utime / 1000000;
  int64_t us = utime % 1000000;
  if (us < 0) {
    us += 1000000;
    --secs;
  }
  int64_t days = secs / 86400;
  int64_t sod = secs % 86400;
  if (sod < 0) {
    sod += 86400;
    --days;
  }
  int64_t y = 0;
  unsigned m = 0, d = 0;
  civilFromDays(days, y, m, d);
  return pad(y, 4) + "-" + pad(m, 2) + "-" + pad(d, 2) + "T" + pad(sod / 3600, 2) + ":" + pad(sod / 60 % 60, 2) + ":" +
         pad(sod % 60, 2) + "." + pad(us, 6) + "Z";
}

std::string formatExit(int64_t utime, const ChildExit& e, double up_s) {
  std::string s = head("exit", utime) + " pid=" + std::to_string(e.pid);
  s += e.signaled ? " signal=" + std::to_string(e.signal) + " name=" + signalName(e.signal)
                  : " code=" + std::to_string(e.code);
  return s + " up_s=" + fixed3(up_s);
}

std::string formatSpawn(int64_t utime, int64_t pid, int64_t start) {
  return head("spawn", utime) + " pid=" + std::to_string(pid) + " start=" + std::to_string(start);
}

std::string formatHeldBack(int64_t utime, const Policy& p) {
  return head("held-back", utime) + " exits=" + std::to_string(p.exitsInWindow()) +
         " span_s=" + fixed3(p.windowSpanS()) + " limit=" + std::to_string(p.limit().exits) +
         " window_s=" + fixed3(p.limit().window_s) + " -- " + heldBackText(p.limit()) + ": not started again (exit " +
         std::to_string(kExitHeldBack) + ")";
}

std::string formatStop(int64_t utime, int signal, int64_t pid) {
  return head("stop", utime) + " signal=" + std::to_string(signal) + " name=" + signalName(signal) +
         " pid=" + std::to_string(pid);
}

std::optional<Record> parseRecord(const std::string& line) {
  const std::string prefix = "respawn: ";
  const size_t at = line.find(prefix);
  if (at == std::string::npos) return std::nullopt;
  std::vector<std::string> words;
  size_t i = at + prefix.size();
  while (i < line.size()) {
    const size_t j = line.find(' ', i);
    const size_t end = j == std::string::npos ? line.size() : j;
    if (end > i) words.push_back(line.substr(i, end - i));
    i = end + 1;
  }
  if (words.size() < 3) return std::nullopt;
  Record r;
  r.what = words[0];
  for (size_t k = 2; k < words.size() && words[k] != "--"; ++k) {
    const size_t eq = words[k].find('=');
    if (eq == std::string::npos || eq == 0) return std::nullopt;
    r.fields[words[k].substr(0, eq)] = words[k].substr(eq + 1);
  }
  const auto u = r.fields.find("utime");
  if (u == r.fields.end() || u->second.empty()) return std::nullopt;
  char* rest = nullptr;
  r.utime = std::strtoll(u->second.c_str(), &rest, 10);
  if (*rest != '\0' || isoUtc(r.utime) != words[1]) return std::nullopt;
  return r;
}

std::string heldBackText(const CrashLoop& limit) {
  std::string w = fixed3(limit.window_s);
  while (w.back() == '0') w.pop_back();
  if (w.back() == '.') w.pop_back();
  return "held back: crash loop (" + std::to_string(limit.exits) + " exits in " + w + " s)";
}

}  // namespace mocart::respawn
