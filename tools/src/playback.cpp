// mocart-playback: publishes a log onto the bus: speed factor or as fast as possible, channel filter, start/end
// time, and a lockstep mode in which each sensor message waits for the estimator's acknowledgement.
// Exit 1 if an acknowledgement timed out. Logic: mocart/tools/playback.hpp.
#include "mocart/tools/playback.hpp"
#include "mocart/cli.hpp"

#include <spdlog/spdlog.h>

int main(int argc, char** argv) {
  CLI::App app{"mocart-playback: publish an LCM log onto the bus"};
  std::string log, lcm_url;
  mocart::tools::playback::Options o;
  app.add_option("log", log, "LCM log to play")->required();
  app.add_option("-s,--speed", o.speed, "speed factor (2 = twice real time)")->check(CLI::PositiveNumber);
  app.add_flag("--fast", o.fast, "as fast as possible (no timing)");
  app.add_option("-c,--channels", o.channels, "only channels matching this regex");
  app.add_option("-x,--exclude", o.exclude,
                 "skip channels matching this regex (with --lockstep the default skips the estimator's own outputs)");
  app.add_option("--start", o.start_s, "start this many seconds after the log's first event");
  app.add_option("--end", o.end_s, "stop this many seconds after the log's first event (default: the end)");
  app.add_flag("--lockstep", o.lockstep,
               "wait for ESTIMATOR_ACK after each sensor message (deterministic replay; start mocart-estimator --ack)");
  app.add_option("--ack-timeout", o.ack_timeout_s, "longest wait for one acknowledgement, s")
      ->check(CLI::PositiveNumber);
  app.add_option("--lcm-url", lcm_url, "LCM URL");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-playback");
  mocart::installStopHandler();
  return mocart::guardedMain([&] {
    mocart::LogReader reader(log);
    mocart::tools::playback::Plan plan(o);  // a bad regex stops it here, before it joins the bus
    auto bus = mocart::openBus(lcm_url);
    mocart::StatusReporter status(bus.get(), "mocart-playback");
    const auto st = mocart::tools::playback::run(*bus, reader, plan, o, &status);
    spdlog::info("published {} events ({} filtered out){}", st.published, st.filtered,
                 o.lockstep ? ", " + std::to_string(st.ack_timeouts) + " acknowledgement timeouts" : std::string());
    if (st.undecodable) spdlog::warn("the estimator could not decode {} sensor messages", st.undecodable);
    if (!st.damage.empty()) spdlog::warn("log damaged: {}", st.damage);
    return st.ack_timeouts ? mocart::kExitFailed : mocart::kExitOk;
  });
}
