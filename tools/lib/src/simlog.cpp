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
  // Streamed: each message is made and written as it is due (memory flat for an hour-long session); progress in
  // simulated seconds.
  const double total_s = sc.duration_s();
  std::function<void(double)> sim_progress;
  if (on_progress) sim_progress = [&](double f) { on_progress(f * total_s, total_s); };
  LogWriter w(out);
  size_t events = 0;
  forEachSimEvent(
      sc, kSimAll, 1.0,
      [&](const SimEvent& e) {
        w.write(e.utime, e.channel, e.bytes);
        ++events;
      },
      sim_progress);
  w.close();
  return summaryOf(sc, events);
}

}  // namespace mocart::tools::simlog
