// mocart-respawn's decisions and records (tools/respawn/include/mocart/respawn/policy.hpp): the restart policy, the
// crash loop's window, the exit record's format and its parsing back (the drill reads it to time each restart).
#include "mocart/respawn/policy.hpp"

#include <gtest/gtest.h>

using namespace mocart::respawn;

namespace {
ChildExit killed(int64_t pid, int sig = 9) {
  ChildExit e;
  e.pid = pid;
  e.signaled = true;
  e.signal = sig;
  return e;
}
ChildExit exited(int64_t pid, int code) {
  ChildExit e;
  e.pid = pid;
  e.code = code;
  return e;
}
constexpr int64_t kS = 1000000;  // us
}  // namespace

TEST(RespawnPolicy, RestartPolicies) {
  Policy unexpected(Restart::kUnexpected, {});
  EXPECT_EQ(unexpected.onExit(killed(1), 0), Action::kRespawn);
  EXPECT_EQ(unexpected.onExit(exited(2, 1), kS), Action::kRespawn);
  EXPECT_EQ(unexpected.onExit(exited(3, 0), 2 * kS), Action::kExit);  // a clean end (a finite driver) is not restarted
  Policy always(Restart::kAlways, {});
  EXPECT_EQ(always.onExit(exited(4, 0), 0), Action::kRespawn);
  Policy never(Restart::kNever, {});
  EXPECT_EQ(never.onExit(killed(5), 0), Action::kExit);
  EXPECT_EQ(never.exitsInWindow(), 0);
  EXPECT_EQ(parseRestart("always"), Restart::kAlways);
  EXPECT_EQ(parseRestart("never"), Restart::kNever);
  EXPECT_FALSE(parseRestart("sometimes"));
  EXPECT_EQ(shellStatus(killed(6, 9)), 137);
  EXPECT_EQ(shellStatus(exited(7, 2)), 2);
}

TEST(RespawnPolicy, TheNthExitWithinTheWindowHoldsBack) {
  Policy p(Restart::kUnexpected, {3, 10.0});
  EXPECT_EQ(p.onExit(exited(1, 2), 0), Action::kRespawn);
  EXPECT_EQ(p.onExit(exited(2, 2), 4 * kS), Action::kRespawn);
  EXPECT_EQ(p.onExit(exited(3, 2), 9 * kS), Action::kHoldBack);  // 3 exits in 9 s
  EXPECT_EQ(p.exitsInWindow(), 3);
  EXPECT_DOUBLE_EQ(p.windowSpanS(), 9.0);
}

TEST(RespawnPolicy, ExitsOlderThanTheWindowAreForgotten) {
  Policy p(Restart::kAlways, {3, 10.0});
  EXPECT_EQ(p.onExit(killed(1), 0), Action::kRespawn);
  EXPECT_EQ(p.onExit(killed(2), 6 * kS), Action::kRespawn);
  EXPECT_EQ(p.onExit(killed(3), 10 * kS), Action::kRespawn);  // the first is exactly 10 s old: out of the window
  EXPECT_EQ(p.exitsInWindow(), 2);
  EXPECT_EQ(p.onExit(killed(4), 25 * kS), Action::kRespawn);  // all gone: one crash a quarter minute is no loop
  EXPECT_EQ(p.exitsInWindow(), 1);
  Policy one(Restart::kAlways, {1, 10.0});
  EXPECT_EQ(one.onExit(killed(5), 0), Action::kHoldBack);  // exits: 1 means no restart at all
}

TEST(RespawnRecords, IsoUtcToTheMicrosecond) {
  EXPECT_EQ(isoUtc(0), "1970-01-01T00:00:00.000000Z");
  EXPECT_EQ(isoUtc(1765768502123456), "2025-12-15T03:15:02.123456Z");
  EXPECT_EQ(isoUtc(951782400000001), "2000-02-29T00:00:00.000001Z");  // a leap day of a century year
  EXPECT_EQ(isoUtc(-1), "1969-12-31T23:59:59.999999Z");
}

TEST(RespawnRecords, ExitAndSpawnRecordsReadBack) {
  const std::string line = formatExit(1765768502123456, killed(4242), 12.3456);
  EXPECT_EQ(line,
            "respawn: exit 2025-12-15T03:15:02.123456Z utime=1765768502123456 pid=4242 signal=9 name=SIGKILL "
            "up_s=12.346");
  // In supervisord's log the line may follow other output; the child's own lines are not records.
  const auto r = parseRecord(line);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->what, "exit");
  EXPECT_EQ(r->utime, 1765768502123456);
  EXPECT_EQ(r->fields.at("pid"), "4242");
  EXPECT_EQ(r->fields.at("name"), "SIGKILL");
  EXPECT_EQ(parseRecord(formatExit(5, exited(7, 2), 0.0))->fields.at("code"), "2");
  const auto s = parseRecord(formatSpawn(1765768502123999, 4250, 2));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->what, "spawn");
  EXPECT_EQ(s->fields.at("start"), "2");
  const auto stop = parseRecord(formatStop(9, 2, 4250));
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->fields.at("name"), "SIGINT");
  EXPECT_FALSE(parseRecord("[2025-12-15 03:15:02.123] [estimator] [info] resumed the session"));
  EXPECT_FALSE(parseRecord("respawn: exit 2025-12-15T03:15:02.123456Z utime=1765768502123457 pid=1"));  // disagree
  EXPECT_FALSE(parseRecord("respawn: exit 1970-01-01T00:00:00.000005Z utime=5x pid=1"));
  EXPECT_FALSE(parseRecord("respawn: cannot fork: Resource temporarily unavailable"));
}

TEST(RespawnRecords, HeldBackRecordNamesTheLoopAndTheLimit) {
  Policy p(Restart::kUnexpected, {5, 10.0});
  for (int i = 0; i < 5; ++i) p.onExit(exited(i, 2), i * 20000);
  const auto r = parseRecord(formatHeldBack(7, p));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->what, "held-back");
  EXPECT_EQ(r->fields.at("exits"), "5");
  EXPECT_EQ(r->fields.at("span_s"), "0.080");
  EXPECT_EQ(r->fields.at("limit"), "5");
  EXPECT_NE(formatHeldBack(7, p).find("-- held back: crash loop (5 exits in 10 s): not started again (exit 125)"),
            std::string::npos);
  EXPECT_EQ(heldBackText({3, 2.5}), "held back: crash loop (3 exits in 2.5 s)");
  EXPECT_EQ(signalName(15), "SIGTERM");
  EXPECT_EQ(signalName(40), "SIG40");
}
