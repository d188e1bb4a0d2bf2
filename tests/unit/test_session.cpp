// Joining a cart's session (bus/session.hpp), a simulated driver restarted mid-session (SimSource's late join)
// and a restarted recorder's next file (recorder::nextFreeIndex).
#include "mocart/channels.hpp"
#include "mocart/convert.hpp"
#include "mocart/drivers/source.hpp"
#include "mocart/process.hpp"
#include "mocart/recorder.hpp"
#include "mocart/session.hpp"

#include <gtest/gtest.h>
#include <mocart/cart_session_t.hpp>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

using namespace mocart;

namespace {
std::string tempDir() {
  char t[] = "/tmp/mocart-session-XXXXXX";
  return mkdtemp(t);
}
}  // namespace

TEST(Session, FileRoundTripAndMalformedFilesRefused) {
  const CartSession s{"lab-cart", "20261215-031502", 1765768502000000, false};
  const auto back = parseSession(formatSession(s));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->cart, "lab-cart");
  EXPECT_EQ(back->session_id, "20261215-031502");
  EXPECT_EQ(back->start_utime, 1765768502000000);
  EXPECT_FALSE(parseSession("cart=x\nsession_id=\nstart_utime=5\n"));    // no id
  EXPECT_FALSE(parseSession("cart=x\nsession_id=a\nstart_utime=5x\n"));  // not a number
  EXPECT_FALSE(parseSession("cart=x\nsession_id=a\n"));                  // no start
  EXPECT_FALSE(parseSession("colour=red\nsession_id=a\nstart_utime=5\n"));

  const std::string dir = tempDir();
  EXPECT_FALSE(readSavedSession(dir));  // none kept yet
  saveSession(dir, s);
  const auto kept = readSavedSession(dir);
  ASSERT_TRUE(kept);
  EXPECT_TRUE(kept->rejoined);
  EXPECT_EQ(kept->session_id, s.session_id);
  std::ofstream(dir + "/session") << "garbage";
  try {
    readSavedSession(dir);
    FAIL() << "a malformed session file was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/session: not a session file"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(Session, JoinsTheAnnouncedSessionThenRejoinsFromTheStateFolder) {
  const std::string dir = tempDir();
  setenv("MOCART_STATE_DIR", dir.c_str(), 1);
  lcm::LCM bus("memq://");
  ASSERT_TRUE(bus.good());
  cart_session_t bad{};  // no session id: counted and skipped
  bad.start_utime = 5;
  cart_session_t m{};
  m.utime = 1, m.cart = "lab-cart", m.session_id = "s1", m.start_utime = 7000000, m.state = "starting";
  // The launcher announces repeatedly (4 Hz); here every 20 ms, from its own thread, until the join is done.
  std::atomic<bool> done{false};
  std::thread launcher([&] {
    for (int i = 0; i < 100 && !done; ++i) {
      bus.publish(channels::kCartSession, &bad);
      bus.publish(channels::kCartSession, &m);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  const auto joined = joinSession(bus, 2.0);
  done = true;
  launcher.join();
  ASSERT_TRUE(joined);
  EXPECT_EQ(joined->session_id, "s1");
  EXPECT_EQ(joined->start_utime, 7000000);
  EXPECT_FALSE(joined->rejoined);
  // A restart: nothing on the bus, the state folder has it.
  lcm::LCM quiet("memq://");
  const auto again = joinSession(quiet, 0.2);
  ASSERT_TRUE(again);
  EXPECT_TRUE(again->rejoined);
  EXPECT_EQ(again->session_id, "s1");
  // No state folder and nothing announced: a clear error, not a guess.
  unsetenv("MOCART_STATE_DIR");
  EXPECT_THROW(joinSession(quiet, 0.2), InputError);
  std::filesystem::remove_all(dir);
}

TEST(Session, ARestartedSimDriverSkipsWhatWasDueWhileItWasDown) {
  // 100 messages at 10 ms from a start 0.5 s ago: a late first start sends them all (at once); a rejoin skips the
  // 50 already due.
  const int64_t start = wallUtime() - 500000;
  auto events = [&] {
    std::vector<SimEvent> v;
    for (int i = 0; i < 100; ++i) v.push_back(SimEvent{start + i * 10000, "X", {}});
    return v;
  };
  drivers::SimSource first(events(), start, 1.0, "x", false);
  drivers::SimSource rejoin(events(), start, 1.0, "x", true);
  drivers::Outgoing a, b;
  ASSERT_TRUE(first.next(a));
  ASSERT_TRUE(rejoin.next(b));
  EXPECT_EQ(a.utime, start);
  EXPECT_EQ(first.skipped(), 0);
  EXPECT_NEAR(static_cast<double>(rejoin.skipped()), 50.0, 3.0);  // 0.5 s at 100 Hz, give or take the test's own few ms
  EXPECT_EQ(b.utime, start + rejoin.skipped() * 10000);
}

TEST(Session, ASimulatedSourceMakesEachMessageOneAheadOfItsTurn) {
  // A session made as it is published: after k messages the source has asked for k + 1 (the one it waits to send),
  // never the session whole. Messages due in the past (a start 1 s ago) are sent at once, so nothing sleeps.
  const int64_t start = wallUtime() - 1000000;
  int made = 0;
  drivers::SimSource src(
      [&](SimEvent& ev) {
        if (made == 1000) return false;
        ev = SimEvent{start + made * 1000, "X", {}};
        ++made;
        return true;
      },
      start, 1.0, "x");
  drivers::Outgoing out;
  for (int k = 1; k <= 10; ++k) {
    ASSERT_TRUE(src.next(out));
    EXPECT_EQ(out.utime, start + (k - 1) * 1000);
    EXPECT_EQ(made, k + 1);
  }
}

TEST(Session, ARestartedRecorderContinuesAfterItsFiles) {
  const std::string dir = tempDir();
  const std::string base = dir + "/session.lcmlog";
  EXPECT_EQ(recorder::nextFreeIndex(base), 0);
  std::ofstream(base) << "x";
  EXPECT_EQ(recorder::nextFreeIndex(base), 1);
  std::ofstream(recorder::splitFileName(base, 1)) << "x";
  std::ofstream(recorder::splitFileName(base, 2)) << "x";
  EXPECT_EQ(recorder::nextFreeIndex(base), 3);
  std::filesystem::remove(recorder::splitFileName(base, 1));  // a hole is looked past, never filled
  EXPECT_EQ(recorder::nextFreeIndex(base), 3);
  std::filesystem::remove_all(dir);
}
