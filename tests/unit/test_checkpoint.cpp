// The estimator's checkpoint (core/checkpoint.hpp) and resume after a crash: the bytes (round trip, corruption,
// truncation, version), the resume rule, the session's poses continuing across a gap of lost inputs, the gyro pose
// not valid until the next standstill, and the output sequence numbers continuing with a gap (EstimatorNode).
#include "mocart/channels.hpp"
#include "mocart/checkpoint_file.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/checkpoint.hpp"
#include "mocart/core/estimator.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/sim/scenario.hpp"
#include "mocart/sim_events.hpp"

#include "test_sim_inputs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <map>

using namespace mocart;

namespace {

constexpr uint64_t kSeed = 11;
constexpr int64_t kStartUs = 1700000000000000;
constexpr double kGapS = 1.0;               // inputs lost while the estimator is down
constexpr double kLostAfterCkptS = 0.15;    // inputs processed after the last checkpoint, lost with the crash
constexpr double kDistanceTolM = 0.05;      // the brief's tolerance on the final distance
constexpr double kFootDistanceTolM = 0.25;  // foot predicts across the gap with its speed (a 1 s frame gap)

int64_t timeOf(const EstimatorInput& in) {
  return std::visit([](const auto& s) { return s.time_us; }, in);
}

std::vector<EstimatorInput> inputs(const sim::Scenario& sc) { return test::simInputs(sc); }

struct Session {
  sim::ScenarioConfig cfg = sim::namedScenario("straight_20m");
  sim::Scenario sc{cfg, kSeed, kStartUs};
  std::vector<EstimatorInput> in = inputs(sc);
  EstimatorConfig ec() const {
    EstimatorConfig c;
    c.wheels = cfg.nominal;
    return c;
  }
};

struct Finals {
  std::map<Method, CartPose> last;
  std::vector<CartPose> gyro_after;  // gyro poses after the restart
};

void take(const EstimatorOutputs& o, Finals& f, bool after) {
  for (const CartPose& p : o.poses) {
    f.last[p.method] = p;
    if (after && p.method == Method::kGyro) f.gyro_after.push_back(p);
  }
}

Finals uninterrupted(const Session& s) {
  Estimator est(s.ec());
  Finals f;
  for (const auto& x : s.in) take(est.push(x), f, false);
  take(est.flush(), f, false);
  return f;
}

/// Runs until crash_s after the start, with a checkpoint kLostAfterCkptS before the crash; loses kGapS of inputs;
/// a new estimator resumes from the checkpoint's bytes. Returns its final poses.
Finals interrupted(const Session& s, double crash_s, int64_t* first_after_idx = nullptr) {
  const int64_t t0 = timeOf(s.in.front());
  const int64_t ckpt_us = t0 + secondsToUs(crash_s - kLostAfterCkptS);
  const int64_t crash_us = t0 + secondsToUs(crash_s);
  const int64_t back_us = crash_us + secondsToUs(kGapS);
  Estimator a(s.ec());
  Finals f;
  std::vector<uint8_t> bytes;
  size_t i = 0;
  for (; i < s.in.size() && timeOf(s.in[i]) < crash_us; ++i) {
    take(a.push(s.in[i]), f, false);
    if (bytes.empty() && timeOf(s.in[i]) >= ckpt_us) bytes = encodeCheckpoint(Checkpoint{false, a.checkpoint(), {}, 0});
  }
  while (i < s.in.size() && timeOf(s.in[i]) < back_us) ++i;  // down: lost
  const DecodedCheckpoint d = decodeCheckpoint(bytes);
  EXPECT_TRUE(d.checkpoint) << d.error;
  Estimator b(s.ec());
  const EstimatorInput& first = s.in[i];
  const std::string why =
      resumeRefusal(d.checkpoint->estimator, streamOf(first), std::visit([](const auto& x) { return x.seq; }, first),
                    timeOf(first), s.ec().resume_max_gap_s);
  EXPECT_EQ(why, "");
  EXPECT_TRUE(b.resume(d.checkpoint->estimator));
  if (first_after_idx) *first_after_idx = static_cast<int64_t>(i);
  for (; i < s.in.size(); ++i) take(b.push(s.in[i]), f, true);
  take(b.flush(), f, true);
  return f;
}

}  // namespace

TEST(Checkpoint, BytesRoundTrip) {
  const Session s;
  Estimator est(s.ec());
  for (size_t i = 0; i < s.in.size() / 2; ++i) est.push(s.in[i]);
  Checkpoint c{false, est.checkpoint(), {{"CART_POSE_ODOM", 812}, {"MARKERS_WORLD", 95}}, 2};
  const std::vector<uint8_t> bytes = encodeCheckpoint(c);
  const DecodedCheckpoint d = decodeCheckpoint(bytes);
  ASSERT_TRUE(d.checkpoint) << d.error;
  EXPECT_EQ(encodeCheckpoint(*d.checkpoint), bytes);
  constexpr size_t kMaxBytes = 16384;  // written every 0.2 s of input time: it must stay small
  EXPECT_LT(bytes.size(), kMaxBytes);
  std::printf("checkpoint of a straight_20m session half-way: %zu bytes\n", bytes.size());
  EXPECT_FALSE(d.checkpoint->closed);
  EXPECT_EQ(d.checkpoint->resumes, 2);
  ASSERT_EQ(d.checkpoint->output_seq.size(), 2u);
  EXPECT_EQ(d.checkpoint->output_seq[0].second, 812);
  const EstimatorState& e = d.checkpoint->estimator;
  ASSERT_TRUE(e.last_enc);
  EXPECT_EQ(e.last_enc->left_count, c.estimator.last_enc->left_count);
  EXPECT_EQ(e.last_seq, c.estimator.last_seq);
  constexpr size_t kStatefulMethods = 4;  // foot, odom, gyro, fused
  EXPECT_EQ(e.methods.size(), kStatefulMethods);
  // Resumed during the initial standstill (nothing marked unknown yet), the estimator gives the same state again.
  Estimator still(s.ec());
  for (size_t i = 0; i < s.in.size() && timeOf(s.in[i]) < timeOf(s.in.front()) + secondsToUs(3.0); ++i)
    still.push(s.in[i]);
  const std::vector<uint8_t> still_bytes = encodeCheckpoint(Checkpoint{false, still.checkpoint(), {}, 0});
  Estimator again(s.ec());
  ASSERT_TRUE(again.resume(decodeCheckpoint(still_bytes).checkpoint->estimator));
  EXPECT_EQ(encodeCheckpoint(Checkpoint{false, again.checkpoint(), {}, 0}), still_bytes);
}

TEST(Checkpoint, CorruptTruncatedAndWrongVersionBytesAreRefused) {
  const Session s;
  Estimator est(s.ec());
  for (size_t i = 0; i < 3000; ++i) est.push(s.in[i]);
  const std::vector<uint8_t> good = encodeCheckpoint(Checkpoint{false, est.checkpoint(), {}, 0});
  ASSERT_TRUE(decodeCheckpoint(good).checkpoint);

  std::vector<uint8_t> corrupt = good;
  corrupt[corrupt.size() / 2] ^= 0x10;
  DecodedCheckpoint d = decodeCheckpoint(corrupt);
  EXPECT_FALSE(d.checkpoint);
  EXPECT_NE(d.error.find("checksum"), std::string::npos) << d.error;

  for (size_t cut : {size_t{0}, size_t{10}, good.size() / 2, good.size() - 1}) {
    d = decodeCheckpoint(good.data(), cut);
    EXPECT_FALSE(d.checkpoint) << cut;
    EXPECT_NE(d.error.find("truncated"), std::string::npos) << d.error;
  }

  std::vector<uint8_t> v2 = good;
  v2[4] = static_cast<uint8_t>(kCheckpointVersion + 1);
  d = decodeCheckpoint(v2);
  EXPECT_FALSE(d.checkpoint);
  EXPECT_NE(d.error.find("version"), std::string::npos) << d.error;

  std::vector<uint8_t> magic = good;
  magic[0] = 'X';
  EXPECT_FALSE(decodeCheckpoint(magic).checkpoint);
}

TEST(Checkpoint, DamagedPayloadsWithAValidChecksumNeverCrashTheDecoderOrTheResume) {
  // What the checksum cannot catch (a bug, a hand-edited file): every byte of the payload changed in turn, the
  // checksum recomputed. Decoding either fails cleanly or gives a state the estimator resumes from or refuses.
  const Session s;
  Estimator est(s.ec());
  for (size_t i = 0; i < s.in.size() / 2; ++i) est.push(s.in[i]);
  const std::vector<uint8_t> good = encodeCheckpoint(Checkpoint{false, est.checkpoint(), {{"CART_POSE_ODOM", 7}}, 0});
  constexpr size_t kHeader = 16, kCrc = 4;
  constexpr size_t kResumeEvery = 13;  // resuming is slower than decoding: every 13th damaged byte
  int decoded = 0, refused = 0;
  for (size_t k = kHeader; k + kCrc < good.size(); ++k) {
    std::vector<uint8_t> b = good;
    b[k] ^= 0xA5;
    const uint32_t crc = crc32(b.data(), b.size() - kCrc);
    putLe32(&b[b.size() - kCrc], crc);
    const DecodedCheckpoint d = decodeCheckpoint(b);
    if (!d.checkpoint) {
      ++refused;
      EXPECT_FALSE(d.error.empty());
      continue;
    }
    ++decoded;
    if (k % kResumeEvery == 0) {
      Estimator e(s.ec());
      if (e.resume(d.checkpoint->estimator)) {
        for (size_t i = s.in.size() / 2 + 300; i < s.in.size() / 2 + 400; ++i) e.push(s.in[i]);
      }
    }
  }
  EXPECT_GT(decoded, 0);
  EXPECT_GT(refused, 0);
}

TEST(Checkpoint, AStateThatDoesNotFitLeavesTheEstimatorFresh) {
  const Session s;
  Estimator est(s.ec());
  for (size_t i = 0; i < 3000; ++i) est.push(s.in[i]);
  EstimatorState st = est.checkpoint();
  st.methods[1].second.resize(3);  // a method's bytes cut short
  Estimator fresh(s.ec());
  EXPECT_FALSE(fresh.resume(st));
  EXPECT_EQ(fresh.newestProcessedUs(), std::numeric_limits<int64_t>::min());
}

TEST(Checkpoint, ResumeRuleNeedsTheSameNumberingAndAShortGap) {
  EstimatorState st;
  st.last_seq = {500, 400, 100};
  st.last_processed_us = {10'000'000, 10'000'000, 9'990'000};
  st.newest_us = 10'000'000;
  constexpr double kMaxGapS = 30.0;
  EXPECT_EQ(resumeRefusal(st, Stream::kEncoders, 450, 11'000'000, kMaxGapS), "");
  EXPECT_NE(resumeRefusal(st, Stream::kEncoders, 0, 11'000'000, kMaxGapS), "");    // a new numbering
  EXPECT_NE(resumeRefusal(st, Stream::kEncoders, 400, 11'000'000, kMaxGapS), "");  // not after the checkpoint
  EXPECT_NE(resumeRefusal(st, Stream::kGyro, 501, 9'000'000, kMaxGapS), "");       // stamped before it
  EXPECT_NE(resumeRefusal(st, Stream::kMocap, 101, 41'000'001, kMaxGapS), "");     // more than 30 s later
  EXPECT_EQ(resumeRefusal(st, Stream::kMocap, 101, 40'000'000, kMaxGapS), "");
}

TEST(Checkpoint, AnInterruptedSessionEndsWhereTheUninterruptedOneDoes) {
  const Session s;
  const Finals ref = uninterrupted(s);
  ASSERT_NEAR(ref.last.at(Method::kOdom).distance_m, 20.0, 0.5);
  // Interrupted while standing at the start, while accelerating, mid-walk and near the end.
  for (double crash_s : {3.0, 6.5, 10.0, 16.0}) {
    const Finals f = interrupted(s, crash_s);
    for (Method m : {Method::kOdom, Method::kGyro, Method::kFused}) {
      EXPECT_NEAR(f.last.at(m).distance_m, ref.last.at(m).distance_m, kDistanceTolM)
          << methodName(m) << " crash at " << crash_s << " s";
    }
    EXPECT_NEAR(f.last.at(Method::kOdom).x_m, ref.last.at(Method::kOdom).x_m, kDistanceTolM) << crash_s;
    EXPECT_NEAR(f.last.at(Method::kFoot).distance_m, ref.last.at(Method::kFoot).distance_m, kFootDistanceTolM)
        << crash_s;
    EXPECT_TRUE(f.last.at(Method::kFused).valid) << crash_s;
  }
}

TEST(Checkpoint, TheGyroPoseIsNotValidAfterAResumeUntilTheNextStandstill) {
  const Session s;
  const double crash_s = 10.0;  // moving: the bias was estimated at the start and cannot be known across the gap
  const Finals f = interrupted(s, crash_s);
  ASSERT_FALSE(f.gyro_after.empty());
  // Poses while moving are not valid; the first valid one comes once the cart has stood still gyro_min_still_s.
  size_t first_valid = f.gyro_after.size();
  for (size_t i = 0; i < f.gyro_after.size(); ++i) {
    if (f.gyro_after[i].valid) {
      first_valid = i;
      break;
    }
  }
  ASSERT_LT(first_valid, f.gyro_after.size()) << "never valid again (the session ends standing still)";
  ASSERT_GT(first_valid, 0u);
  const EstimatorConfig ec = s.ec();
  // Stood still (no distance change) for at least gyro_min_still_s before the first valid pose.
  const CartPose& v = f.gyro_after[first_valid];
  int64_t still_since = v.time_us;
  for (size_t i = first_valid; i-- > 0;) {
    if (f.gyro_after[i].distance_m != v.distance_m) break;
    still_since = f.gyro_after[i].time_us;
  }
  EXPECT_GE(usToSeconds(v.time_us - still_since) + 0.011, ec.gyro_bias.min_still_s);
  for (size_t i = first_valid; i < f.gyro_after.size(); ++i) EXPECT_TRUE(f.gyro_after[i].valid);
}

TEST(Checkpoint, ResumedWhileStillAtTheStartTheGyroPoseStaysValid) {
  const Session s;
  const Finals f = interrupted(s, 3.0);  // inside the 5 s initial standstill: the bias estimate just continues
  ASSERT_FALSE(f.gyro_after.empty());
  EXPECT_TRUE(f.gyro_after.back().valid);
  EXPECT_GT(std::count_if(f.gyro_after.begin(), f.gyro_after.end(), [](const CartPose& p) { return p.valid; }),
            static_cast<long>(f.gyro_after.size() * 9 / 10));
}

namespace {
struct Published {
  std::map<std::string, std::vector<int64_t>> seq;  // channel -> seq in publishing order
};
EstimatorNode::Publish recorder(Published& p) {
  return [&p](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
    if (const auto m = decode<cart_pose_t>(b.data(), b.size()); m && methodByChannel(ch)) p.seq[ch].push_back(m->seq);
    if (ch == channels::kMarkersWorldPoints) {
      if (const auto m = decode<markers_world_points_t>(b.data(), b.size())) p.seq[ch].push_back(m->seq);
    }
  };
}
}  // namespace

namespace {
// The checkpoint is taken at the first event at or after crash_s - kLostAfterCkptS; with after_encoders, from the first
// ENCODERS event there on (the fused lane then holds that sample until the instant's frame), at the first event
// after which checkpointDue() says so, as mocart-estimator does.
void checkSeqContinuity(double crash_s, double gap_s, bool after_encoders = false) {
  const Session s;
  const std::vector<SimEvent> ev = simEvents(s.sc, kSimEncoders | kSimGyro | kSimMocap, 1.0);
  const int64_t t0 = ev.front().utime;
  const int64_t ckpt_us = t0 + secondsToUs(crash_s - kLostAfterCkptS), crash_us = t0 + secondsToUs(crash_s);
  const int64_t back_us = crash_us + secondsToUs(gap_s);
  Published before, after;
  EstimatorNode a(s.ec(), recorder(before));
  std::optional<Checkpoint> ckpt;
  size_t i = 0;
  bool marked = false, seen_encoders = false;
  for (; i < ev.size() && ev[i].utime < crash_us; ++i) {
    a.handle(ev[i].channel, ev[i].bytes.data(), ev[i].bytes.size());
    if (!after_encoders) {
      if (!ckpt && ev[i].utime >= ckpt_us) ckpt = decodeCheckpoint(encodeCheckpoint(a.checkpoint())).checkpoint;
      continue;
    }
    if (!marked && ev[i].utime >= ckpt_us - secondsToUs(s.ec().checkpoint_interval_s))
      a.markCheckpointed(), marked = true;
    seen_encoders = seen_encoders || (ev[i].utime >= ckpt_us && ev[i].channel == channels::kEncoders);
    if (marked && !ckpt && seen_encoders && a.checkpointDue()) {
      ckpt = decodeCheckpoint(encodeCheckpoint(a.checkpoint())).checkpoint;
      EXPECT_NE(ev[i].channel, channels::kEncoders);  // not while the fused lane holds that encoder sample
    }
  }
  ASSERT_TRUE(ckpt);
  // Encoder messages the restarted estimator never sees: those after the checkpoint's last one, up to its return.
  const int64_t last_enc_seq = ckpt->estimator.last_seq[static_cast<size_t>(Stream::kEncoders)];
  const int64_t last_mocap_seq = ckpt->estimator.last_seq[static_cast<size_t>(Stream::kMocap)];
  int64_t first_enc_seq_after = -1, first_mocap_seq_after = -1;
  while (i < ev.size() && ev[i].utime < back_us) ++i;
  EstimatorNode b(s.ec(), recorder(after));
  b.armResume(*ckpt);
  for (; i < ev.size(); ++i) {
    if (first_enc_seq_after < 0 && ev[i].channel == channels::kEncoders) {
      first_enc_seq_after = decode<encoders_t>(ev[i].bytes.data(), ev[i].bytes.size())->seq;
    }
    if (first_mocap_seq_after < 0 && ev[i].channel == channels::kMocapPoints) {
      first_mocap_seq_after = decode<mocap_points_t>(ev[i].bytes.data(), ev[i].bytes.size())->seq;
    }
    b.handle(ev[i].channel, ev[i].bytes.data(), ev[i].bytes.size());
  }
  b.flush();
  EXPECT_TRUE(b.resumed());
  EXPECT_NE(b.takeResumeNote().find("resumed"), std::string::npos);
  const int64_t missed_encoders = first_enc_seq_after - last_enc_seq - 1;
  ASSERT_GT(missed_encoders, 50 * gap_s);  // at 100 Hz
  std::map<std::string, int64_t> next;
  for (const auto& [ch, n] : ckpt->output_seq) next[ch] = n;
  for (const char* ch : {"CART_POSE_ODOM", "CART_POSE_GYRO", "CART_POSE_FUSED"}) {
    ASSERT_FALSE(after.seq[ch].empty()) << ch;
    EXPECT_EQ(after.seq[ch].front(), next[ch] + missed_encoders) << ch;  // the rule of lcmtypes/README.md
    EXPECT_GT(after.seq[ch].front(), before.seq[ch].back()) << ch;       // never back, never repeated
    for (size_t k = 1; k < after.seq[ch].size(); ++k) ASSERT_EQ(after.seq[ch][k], after.seq[ch][k - 1] + 1) << ch;
  }
  const int64_t missed_frames = first_mocap_seq_after - last_mocap_seq - 1;
  ASSERT_GT(missed_frames, 50 * gap_s);
  for (const char* ch : {"CART_POSE_FOOT", "CART_POSE_FOOT_RAW", "MARKERS_WORLD_POINTS"}) {
    ASSERT_FALSE(after.seq[ch].empty()) << ch;
    EXPECT_EQ(after.seq[ch].front(), next[ch] + missed_frames) << ch;
    EXPECT_GT(after.seq[ch].front(), before.seq[ch].back()) << ch;
  }
  int64_t resumes = -1, gap_us = -1;
  for (const auto& [k, v] : b.counters()) {
    if (k == "resumes") resumes = v;
    if (k == "resume_gap_us") gap_us = v;
  }
  EXPECT_EQ(resumes, 1);
  EXPECT_NEAR(usToSeconds(gap_us), gap_s + kLostAfterCkptS, 0.05);
}
}  // namespace

TEST(Checkpoint, OutputSequenceNumbersContinueWithAGapOfTheMissedInputs) {
  checkSeqContinuity(10.0, kGapS);
  // A gap longer than the input gate's max_seq_jump (1000 messages at 100 Hz): still the exact count.
  constexpr double kLongGapS = 19.0;
  checkSeqContinuity(2.0, kLongGapS);
}

// A checkpoint due while a lane holds an input (here the fused lane, the encoder sample odom already posed, until the
// instant's frame) waits until none does: what a lane holds is not in the checkpoint, so the poses it makes of it
// before a crash would be numbered again after the resume, and that method's gap in the log would come out short of
// the inputs missed (integration.estimator_resume: 196 for 203). Here: the checkpoint is not taken after the ENCODERS
// event, and every method's numbering still continues exactly.
TEST(Checkpoint, ACheckpointWaitsUntilNoLaneHoldsAnInput) {
  checkSeqContinuity(10.0, kGapS, true);
  checkSeqContinuity(4.37, kGapS, true);
}

TEST(Checkpoint, AClosedCheckpointOrANewNumberingStartsFresh) {
  const Session s;
  const std::vector<SimEvent> ev = simEvents(s.sc, kSimEncoders | kSimGyro | kSimMocap, 1.0);
  Published p;
  EstimatorNode a(s.ec(), recorder(p));
  for (size_t i = 0; i < 3000; ++i) a.handle(ev[i].channel, ev[i].bytes.data(), ev[i].bytes.size());
  Checkpoint closed = a.checkpoint();
  closed.closed = true;
  EstimatorNode b(s.ec(), recorder(p));
  b.armResume(closed);
  EXPECT_NE(b.takeResumeNote().find("closed"), std::string::npos);
  b.handle(ev[3000].channel, ev[3000].bytes.data(), ev[3000].bytes.size());
  EXPECT_FALSE(b.resumed());
  // The same session replayed from its start (sensors numbering from 0 again): a new session.
  EstimatorNode c(s.ec(), recorder(p));
  c.armResume(a.checkpoint());
  c.handle(ev[0].channel, ev[0].bytes.data(), ev[0].bytes.size());
  EXPECT_FALSE(c.resumed());
  EXPECT_NE(c.takeResumeNote().find("starting fresh"), std::string::npos);
}

TEST(CheckpointFile, WrittenAtomicallyAndReadBack) {
  const std::string path = ::testing::TempDir() + "mocart_ckpt_test.ckpt";
  std::remove(path.c_str());
  bool missing = false;
  std::string error;
  EXPECT_FALSE(readCheckpointFile(path, &missing, &error));
  EXPECT_TRUE(missing);
  const std::vector<uint8_t> bytes = {1, 2, 3, 250};
  ASSERT_TRUE(writeCheckpointFile(path, bytes, &error)) << error;
  const auto back = readCheckpointFile(path, &missing, &error);
  ASSERT_TRUE(back);
  EXPECT_EQ(*back, bytes);
  EXPECT_FALSE(writeCheckpointFile("/nonexistent-dir/x.ckpt", bytes, &error));
  EXPECT_FALSE(error.empty());
  std::remove(path.c_str());
  EXPECT_EQ(checkpointPath("", "/run/mocart"), "/run/mocart/estimator.ckpt");
  EXPECT_EQ(checkpointPath("/a/b.ckpt", "/run/mocart"), "/a/b.ckpt");
  EXPECT_EQ(checkpointPath("", nullptr), "");
  EXPECT_EQ(checkpointPath("", ""), "");
}
