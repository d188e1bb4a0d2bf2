#include "mocart/tools/playback.hpp"

#include "mocart/io/regex.hpp"

#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/process.hpp"
#include "mocart/seq.hpp"

#include <spdlog/spdlog.h>
#include <mocart/estimator_ack_t.hpp>

#include <cmath>

namespace mocart::tools::playback {

Plan::Plan(const Options& opt)
    : inc_(channelRegex(opt.channels, "--channels")),
      exclude_(opt.lockstep && opt.exclude.empty() ? channels::regexOf(channels::Role::kEstimate) : opt.exclude),
      start_s_(opt.start_s),
      end_s_(opt.end_s) {
  exc_ = channelRegex(exclude_.empty() ? std::string("$^") : exclude_, "--exclude");
}

Plan::Step Plan::step(const LogEvent& ev) {
  if (first_us_ == INT64_MIN) first_us_ = ev.timestamp_us;
  const double t_rel = static_cast<double>(ev.timestamp_us - first_us_) * 1e-6;
  if (t_rel < start_s_) return Step::kBeforeStart;
  if (end_s_ >= 0 && t_rel > end_s_) return Step::kStop;
  if (!std::regex_match(ev.channel, inc_) || std::regex_match(ev.channel, exc_)) return Step::kFiltered;
  return Step::kPublish;
}

std::optional<int64_t> Pacer::due(int64_t log_us, int64_t now_us) {
  if (fast_) return std::nullopt;
  if (!started_) {
    started_ = true;
    wall0_ = now_us;
    log0_ = log_us;
  }
  return wall0_ + static_cast<int64_t>(std::llround(static_cast<double>(log_us - log0_) / speed_));
}

bool AckWaiter::expect(const LogEvent& ev) {
  if (!channels::isSensorChannel(ev.channel)) return false;
  const int64_t seq = messageSeq(ev.data.data(), ev.data.size());
  if (seq < 0) return false;
  channel_ = ev.channel;
  seq_ = seq;
  got_ = false;
  return true;
}

void AckWaiter::onAck(const uint8_t* data, size_t size) {
  const auto a = decode<estimator_ack_t>(data, size);
  if (!a) return void(++bad_);
  if (got_ || a->channel != channel_) return;
  if (a->seq == seq_) {
    got_ = true;
  } else if (a->seq < 0) {
    got_ = true;
    ++undecodable_;
  }
}

namespace {

// A raw subscription decoded through decode<T>'s wire check: LCM's typed handler would run the generated decoder on
// whatever arrives (a string length of 0 throws out of lcm.handle()).
struct AckHandler {
  AckWaiter* waiter;
  void onAck(const lcm::ReceiveBuffer* rb, const std::string&) {
    waiter->onAck(static_cast<const uint8_t*>(rb->data), rb->data_size);
  }
};

bool waitForAck(lcm::LCM& bus, const AckWaiter& waiter, double timeout_s) {
  const int64_t deadline = nowUtime() + static_cast<int64_t>(timeout_s * 1e6);
  while (!waiter.satisfied() && !stopRequested() && nowUtime() < deadline) bus.handleTimeout(20);
  return waiter.satisfied();
}

}  // namespace

Stats run(lcm::LCM& bus, LogReader& reader, Plan& plan, const Options& opt, StatusReporter* status) {
  Pacer pacer(opt.speed, opt.fast);
  AckWaiter waiter;
  AckHandler handler{&waiter};
  lcm::Subscription* sub = nullptr;
  if (opt.lockstep) {
    sub = bus.subscribe(channels::kEstimatorAck, &AckHandler::onAck, &handler);
    sub->setQueueCapacity(0);
  }
  Stats st;
  LogEvent ev;
  if (status) status->setState("running");
  while (!stopRequested() && reader.next(ev)) {
    const Plan::Step s = plan.step(ev);
    if (s == Plan::Step::kStop) break;
    if (s == Plan::Step::kBeforeStart) continue;
    if (s == Plan::Step::kFiltered) {
      ++st.filtered;
      continue;
    }
    if (const auto due = pacer.due(ev.timestamp_us, nowUtime()); due && !sleepUntil(*due)) break;
    const bool wait = opt.lockstep && waiter.expect(ev);
    bus.publish(ev.channel, ev.data.data(), static_cast<unsigned>(ev.data.size()));
    ++st.published;
    if (wait && !waitForAck(bus, waiter, opt.ack_timeout_s) && ++st.ack_timeouts <= 5)
      spdlog::warn("no acknowledgement for {} seq {} within {} s", ev.channel, waiter.seq(), opt.ack_timeout_s);
    st.bad_acks = waiter.bad();
    st.undecodable = waiter.undecodable();
    if (!status) continue;
    status->out() = st.published;
    status->set("filtered", st.filtered);
    status->set("ack_timeouts", st.ack_timeouts);
    status->set("bad_acks", st.bad_acks);
    status->set("undecodable", st.undecodable);
    status->errors() = st.bad_acks;
    status->tick();
  }
  if (sub) bus.unsubscribe(sub);
  if (status) {
    status->setState("finished");
    status->tick(true);
  }
  st.damage = reader.damageReport();
  return st;
}

}  // namespace mocart::tools::playback
