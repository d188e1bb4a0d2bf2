// mocart-upgrade's library: a log whose marker channels are in the old form (every label in every frame: MOCAP,
// MARKERS_WORLD, MARKERS_WORLD_SMOOTHED) comes back in the compact form. The old log is made here from a simulated
// session through mocart-offline (the compact form), each compact frame written as the old message it stands for;
// upgraded, it is that compact log again byte for byte (the compact form's rounding is the only change, and the
// frames came from it).
#include "test_tools_util.hpp"

#include "mocart/channels.hpp"
#include "mocart/compact_markers.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/tools/offline.hpp"
#include "mocart/tools/upgrade.hpp"

#include <gtest/gtest.h>
#include <mocart/markers_world_t.hpp>
#include <mocart/mocap_frame_t.hpp>

#include <array>

using namespace mocart;

namespace {
/// The log at from with every compact marker frame written as its old message (layouts dropped).
void writeOldForm(const std::string& from, const std::string& to) {
  std::array<compact::MarkerChannel, 3> in{compact::MarkerChannel(channels::kMocap),
                                           compact::MarkerChannel(channels::kMarkersWorld),
                                           compact::MarkerChannel(channels::kMarkersWorldSmoothed)};
  LogWriter w(to);
  for (const auto& e : test::readLog(from)) {
    bool marker = false;
    for (size_t k = 0; k < in.size(); ++k) {
      if (in[k].formOf(e.channel) == compact::MarkerChannel::Form::kNone) continue;
      marker = true;
      if (k == 0) {
        in[k].feedMocap(e.channel, e.data.data(), e.data.size(),
                        [&](const StampedMocap& f) { w.write(e.timestamp_us, in[k].legacy(), encode(toLcm(f))); });
      } else {
        in[k].feedWorld(e.channel, e.data.data(), e.data.size(), [&](const WorldMarkers& m, int64_t seq) {
          w.write(e.timestamp_us, in[k].legacy(), encode(toLcm(m, seq)));
        });
      }
    }
    if (!marker) w.write(e.timestamp_us, e.channel, e.data);
  }
  w.close();
}
}  // namespace

TEST(ToolsUpgrade, AnOldFormLogComesBackAsTheCompactOneByteForByte) {
  test::TempDir dir;
  const std::string sim = dir.file("sim.lcmlog"), off = dir.file("off.lcmlog"), old = dir.file("old.lcmlog"),
                    up = dir.file("up.lcmlog");
  test::writeLog(sim, test::simulated("straight_20m", 3));
  {
    LogReader r(sim);
    LogWriter w(off);
    tools::offline::Options opt;
    opt.with_inputs = true;  // MOCAP, MARKERS_WORLD and MARKERS_WORLD_SMOOTHED in one log
    tools::offline::run(r, w, loadSessionConfig("").estimator, opt);
  }
  writeOldForm(off, old);
  LogReader r(old);
  LogWriter w(up);
  const auto s = tools::upgrade::run(r, w);
  std::map<std::string, int64_t> n;
  for (const auto& e : test::readLog(off)) ++n[e.channel];
  EXPECT_EQ(s.upgraded.at(channels::kMocap), n.at(channels::kMocapPoints));
  EXPECT_EQ(s.upgraded.at(channels::kMarkersWorld), n.at(channels::kMarkersWorldPoints));
  EXPECT_EQ(s.upgraded.at(channels::kMarkersWorldSmoothed), n.at(channels::kMarkersWorldSmoothedPoints));
  EXPECT_EQ(s.layouts.at(channels::kMocapLayout), n.at(channels::kMocapLayout));
  EXPECT_TRUE(s.undecodable.empty());
  EXPECT_EQ(s.out_of_range, 0);
  const auto want = test::readLog(off), got = test::readLog(up);
  ASSERT_EQ(got.size(), want.size());
  for (size_t k = 0; k < want.size(); ++k) {
    ASSERT_EQ(got[k].channel, want[k].channel) << "event " << k;
    ASSERT_EQ(got[k].timestamp_us, want[k].timestamp_us) << "event " << k;
    ASSERT_EQ(got[k].data, want[k].data) << "event " << k << " on " << got[k].channel;
  }
}

// A message on an old channel that does not decode is counted and copied as it was (nothing is lost).
TEST(ToolsUpgrade, AnUndecodableOldMessageIsCountedAndCopied) {
  test::TempDir dir;
  {
    LogWriter w(dir.file("in.lcmlog"));
    w.write(5, channels::kMocap, std::vector<uint8_t>(9, 1));
    w.write(6, "FOREIGN", std::vector<uint8_t>(3, 7));
    w.close();
  }
  LogReader r(dir.file("in.lcmlog"));
  LogWriter w(dir.file("out.lcmlog"));
  const auto s = tools::upgrade::run(r, w);
  EXPECT_EQ(s.undecodable.at(channels::kMocap), 1);
  EXPECT_EQ(s.copied, 2);
  const auto got = test::readLog(dir.file("out.lcmlog"));
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].channel, channels::kMocap);
  EXPECT_EQ(got[0].data, std::vector<uint8_t>(9, 1));
}
