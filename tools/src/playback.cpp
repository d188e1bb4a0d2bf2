// mocart-playback: publishes a log onto the bus: speed factor or as fast as possible, channel filter, start/end
// time, and a lockstep mode in which each sensor message waits for the estimator's acknowledgement.
#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <mocart/estimator_ack_t.hpp>

#include <cmath>
#include <regex>

namespace {

int64_t sensorSeq(const mocart::LogEvent& ev) {
  const char* c = ev.channel.c_str();
  if (!std::strcmp(c, mocart::channels::kEncoders)) {
    if (auto m = mocart::decode<mocart::encoders_t>(ev.data.data(), ev.data.size())) return m->seq;
  } else if (!std::strcmp(c, mocart::channels::kGyro)) {
    if (auto m = mocart::decode<mocart::gyro_t>(ev.data.data(), ev.data.size())) return m->seq;
  } else if (!std::strcmp(c, mocart::channels::kMocap)) {
    if (auto m = mocart::decode<mocart::mocap_frame_t>(ev.data.data(), ev.data.size())) return m->seq;
  }
  return -1;
}

struct AckWaiter {
  std::string channel;
  int64_t seq = -1;
  bool got = false;
  int64_t bad = 0;
  // A raw subscription decoded through decode<T>'s wire check: LCM's typed handler would run the generated decoder
  // on whatever arrives (a string length of 0 throws out of lcm.handle()).
  void onAck(const lcm::ReceiveBuffer* rb, const std::string&) {
    const auto a = mocart::decode<mocart::estimator_ack_t>(rb->data, rb->data_size);
    if (!a) return void(++bad);
    if (a->channel == channel && a->seq == seq) got = true;
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mocart-playback: publish an LCM log onto the bus"};
  std::string log, lcm_url, channels_re = ".*", exclude_re;
  double speed = 1.0, start_s = 0.0, end_s = -1.0, ack_timeout_s = 2.0;
  bool fast = false, lockstep = false;
  app.add_option("log", log, "LCM log to play")->required()->check(CLI::ExistingFile);
  app.add_option("-s,--speed", speed, "speed factor (2 = twice real time)")->check(CLI::PositiveNumber);
  app.add_flag("--fast", fast, "as fast as possible (no timing)");
  app.add_option("-c,--channels", channels_re, "only channels matching this regex");
  app.add_option("-x,--exclude", exclude_re,
                 "skip channels matching this regex (with --lockstep the default skips the estimator's own outputs)");
  app.add_option("--start", start_s, "start this many seconds after the log's first event");
  app.add_option("--end", end_s, "stop this many seconds after the log's first event (default: the end)");
  app.add_flag("--lockstep", lockstep,
               "wait for ESTIMATOR_ACK after each sensor message (deterministic replay; start mocart-estimator --ack)");
  app.add_option("--ack-timeout", ack_timeout_s, "longest wait for one acknowledgement, s")->check(CLI::PositiveNumber);
  app.add_option("--lcm-url", lcm_url, "LCM URL");
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-playback");
  mocart::installStopHandler();
  if (lockstep && exclude_re.empty()) exclude_re = "CART_POSE_.*|MARKERS_WORLD|ESTIMATOR_ACK";
  try {
    const std::regex inc(channels_re), exc(exclude_re.empty() ? std::string("$^") : exclude_re);
    auto bus = mocart::openBus(lcm_url);
    mocart::StatusReporter status(bus.get(), "mocart-playback");
    AckWaiter waiter;
    if (lockstep) bus->subscribe(mocart::channels::kEstimatorAck, &AckWaiter::onAck, &waiter)->setQueueCapacity(0);
    mocart::LogReader reader(log);
    mocart::LogEvent ev;
    int64_t first_ts = INT64_MIN, wall0 = 0, ts0 = 0, published = 0, filtered = 0, ack_timeouts = 0;
    status.setState("running");
    while (!mocart::stopRequested() && reader.next(ev)) {
      if (first_ts == INT64_MIN) first_ts = ev.timestamp_us;
      const double t_rel = static_cast<double>(ev.timestamp_us - first_ts) * 1e-6;
      if (t_rel < start_s) continue;
      if (end_s >= 0 && t_rel > end_s) break;
      if (!std::regex_match(ev.channel, inc) || std::regex_match(ev.channel, exc)) {
        ++filtered;
        continue;
      }
      if (!fast) {
        if (wall0 == 0) {
          wall0 = mocart::nowUtime();
          ts0 = ev.timestamp_us;
        }
        const auto due = wall0 + static_cast<int64_t>(std::llround(static_cast<double>(ev.timestamp_us - ts0) / speed));
        if (!mocart::sleepUntil(due)) break;
      }
      const bool wait = lockstep && mocart::channels::isSensorChannel(ev.channel.c_str());
      if (wait) {
        waiter.channel = ev.channel;
        waiter.seq = sensorSeq(ev);
        waiter.got = false;
      }
      bus->publish(ev.channel, ev.data.data(), static_cast<unsigned>(ev.data.size()));
      ++published;
      if (wait && waiter.seq >= 0) {
        const int64_t deadline = mocart::nowUtime() + static_cast<int64_t>(ack_timeout_s * 1e6);
        while (!waiter.got && !mocart::stopRequested() && mocart::nowUtime() < deadline) bus->handleTimeout(20);
        if (!waiter.got) {
          ++ack_timeouts;
          if (ack_timeouts <= 5)
            spdlog::warn("no acknowledgement for {} seq {} within {} s", ev.channel, waiter.seq, ack_timeout_s);
        }
      }
      status.out() = published;
      status.set("filtered", filtered);
      status.set("ack_timeouts", ack_timeouts);
      status.set("bad_acks", waiter.bad);
      status.errors() = waiter.bad;
      status.tick();
    }
    status.setState("finished");
    status.tick(true);
    spdlog::info("published {} events ({} filtered out){}", published, filtered,
                 lockstep ? ", " + std::to_string(ack_timeouts) + " acknowledgement timeouts" : std::string());
    if (!reader.damageReport().empty()) spdlog::warn("log damaged: {}", reader.damageReport());
    return ack_timeouts ? 3 : 0;
  } catch (const std::regex_error& e) {
    spdlog::error("bad channel regex: {}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
