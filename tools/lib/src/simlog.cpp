#include "mocart/tools/simlog.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/sim_events.hpp"

#include <mocart/session_info_t.hpp>

namespace mocart::tools::simlog {

Request like(const std::string& log, Request base) {
  LogReader r(log);
  LogEvent ev;
  while (r.next(ev)) {
    if (ev.channel != channels::kSessionInfo) continue;
    if (auto m = decode<session_info_t>(ev.data.data(), ev.data.size())) {
      base.scenario = m->scenario;
      base.seed = static_cast<uint64_t>(m->seed);
      base.start_utime = m->start_utime;
      return base;
    }
  }
  throw InputError(log + ": no SESSION_INFO (not a simulated session)");
}

namespace {

sim::Scenario scenarioOf(const Request& r, const SessionConfig& session) {
  return sim::Scenario(scenarioFor(r.scenario, session, r.path_file), r.seed, r.start_utime);
}

Written summaryOf(const sim::Scenario& sc, size_t events) {
  Written w;
  w.events = events;
  w.duration_s = sc.duration_s();
  w.path_length_m = sc.path().length();
  return w;
}

}  // namespace

Written describe(const Request& r, const SessionConfig& session) { return summaryOf(scenarioOf(r, session), 0); }

Written write(const Request& r, const SessionConfig& session, const std::string& out,
              const std::function<void(double done_s, double total_s)>& on_progress) {
  const sim::Scenario sc = scenarioOf(r, session);
  // Progress in simulated seconds' worth of work: the simulation and its messages (most of it), then the writing.
  constexpr double kSimShare = 0.9;
  const double total_s = sc.duration_s();
  std::function<void(double)> sim_progress;
  if (on_progress) sim_progress = [&](double f) { on_progress(kSimShare * f * total_s, total_s); };
  const auto events = simEvents(sc, kSimAll, 1.0, sim_progress);
  LogWriter w(out);
  for (size_t i = 0; i < events.size(); ++i) {
    const auto& e = events[i];
    w.write(e.utime, e.channel, e.bytes);
    if (on_progress && (i % 1024 == 0 || i + 1 == events.size()))
      on_progress(
          (kSimShare + (1 - kSimShare) * static_cast<double>(i + 1) / static_cast<double>(events.size())) * total_s,
          total_s);
  }
  w.close();
  return summaryOf(sc, events.size());
}

}  // namespace mocart::tools::simlog
