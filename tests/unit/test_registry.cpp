// The registry of inputs and methods (core/registry.hpp): its ids and bits are the wire's, and a method is added
// through the registry alone: the estimator runs it, the node publishes its poses on its channel, the config accepts
// its name, the channel table knows its channel, and eval reads and scores it.
#include "mocart/analysis/evaluation.hpp"
#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/convert.hpp"
#include "mocart/core/method.hpp"
#include "mocart/core/odometry.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/logio.hpp"
#include "mocart/seq.hpp"
#include "mocart/sim_events.hpp"
#include "mocart/tools/eval_session.hpp"
#include "mocart/wire.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

using namespace mocart;

namespace {

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

/// NAME -> value of every `const <type> PREFIX_NAME = value` in an .lcm file.
std::map<std::string, int> lcmConstants(const std::string& file, const std::string& prefix) {
  std::ifstream in(std::string(MOCART_SOURCE_DIR) + "/lcmtypes/mocart/" + file);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::map<std::string, int> out;
  const std::regex re(prefix + "_([A-Z_]+)\\s*=\\s*(-?[0-9]+)");
  for (std::sregex_iterator it(text.begin(), text.end(), re), end; it != end; ++it) {
    out[(*it)[1].str()] = std::stoi((*it)[2].str());
  }
  return out;
}

/// A method that only integrates the mean wheel travel along a straight line: new code, known nothing of
/// anywhere but the registry.
class StraightLineMethod : public EstimationMethod {
 public:
  static constexpr Method kId{42};  // not a built-in id (those run 1-9)
  explicit StraightLineMethod(const EstimatorConfig& c) : wheels_(c.wheels) {}
  void encoders(const EncoderSample& e, bool rebase, std::vector<CartPose>& poses) override {
    if (last_ && !rebase) {
      const WheelTravel w = wheelTravel(e.left_count - last_->left_count, e.right_count - last_->right_count, wheels_);
      distance_m_ += 0.5 * (w.left_m + w.right_m);
    }
    last_ = e;
    ++samples_;
    CartPose p;
    p.time_us = e.time_us;
    p.method = kId;
    p.x_m = p.distance_m = distance_m_;
    p.valid = true;
    poses.push_back(p);
  }
  void counters(NamedCounters& out) const override { out.emplace_back("straight_line_samples", samples_); }

 private:
  WheelGeometry wheels_;
  std::optional<EncoderSample> last_;
  double distance_m_ = 0.0;
  int64_t samples_ = 0;
};

std::unique_ptr<EstimationMethod> makeStraightLine(const EstimatorConfig& c) {
  return std::make_unique<StraightLineMethod>(c);
}
const MethodInfo kStraightLineRow{StraightLineMethod::kId,
                                  "straight_line",
                                  "CART_POSE_STRAIGHT_LINE",
                                  {128, 0, 128},
                                  true,
                                  "test: mean wheel travel on a straight line",
                                  makeStraightLine,
                                  false};

}  // namespace

TEST(Registry, MethodIdsAreTheWireConstants) {
  const auto wire = lcmConstants("cart_pose_t.lcm", "METHOD");
  ASSERT_EQ(wire.size(), std::size(kBuiltinMethods)) << "every METHOD_ constant has a registry row and back";
  for (const MethodInfo& m : kBuiltinMethods) {
    ASSERT_TRUE(wire.count(upper(m.name))) << m.name;
    EXPECT_EQ(wire.at(upper(m.name)), static_cast<int>(m.id)) << m.name;
    EXPECT_EQ(std::string(m.channel), "CART_POSE_" + upper(m.name));
  }
}

TEST(Registry, StaleBitsAreTheWireConstants) {
  const auto wire = lcmConstants("cart_pose_t.lcm", "STALE");
  ASSERT_EQ(wire.size(), static_cast<size_t>(kNumStreams));
  for (const InputInfo& i : kInputs) {
    EXPECT_EQ(wire.at(upper(i.name)), i.stale_bit) << i.name;
    EXPECT_EQ(&input(i.stream), &i) << "kInputs is indexed by Stream";
    EXPECT_EQ(channels::find(i.channel)->type, i.type);
  }
}

TEST(Registry, NamesAndChannelsLookUp) {
  EXPECT_EQ(methodByName("gyro")->id, Method::kGyro);
  EXPECT_EQ(methodByChannel("CART_POSE_FOOT_RAW")->id, Method::kFootRaw);
  EXPECT_STREQ(methodName(Method{99}), "unknown");
  EXPECT_EQ(inputByChannel("MOCAP")->stream, Stream::kMocap);
  EXPECT_EQ(inputByName("encoders")->stream, Stream::kEncoders);
  EXPECT_EQ(inputByChannel("CART_POSE_GYRO"), nullptr);
  EXPECT_THROW(addMethod(kBuiltinMethods[0]), std::invalid_argument);
}

TEST(Registry, AMethodAddedThroughTheRegistryAloneRunsEverywhere) {
  const std::string channel = kStraightLineRow.channel;
  ASSERT_FALSE(channels::isMocart(channel));
  const auto dir = std::filesystem::temp_directory_path() / ("mocart_registry_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  {
    ScopedMethod added(kStraightLineRow);
    // The channel table, the config loader and the names know it.
    EXPECT_TRUE(channels::isEstimatorChannel(channel));
    // Lockstep playback leaves it out by default (it is an estimator output) and sequence numbers are read on it.
    EXPECT_TRUE(std::regex_match(channel, std::regex(channels::regexOf(channels::Role::kEstimate))));
    EXPECT_TRUE(channels::find(channel)->numbered);
    EXPECT_STREQ(methodName(StraightLineMethod::kId), "straight_line");
    const std::string cfg_path = (dir / "session.yaml").string();
    std::ofstream(cfg_path) << "estimator:\n  markers_method: straight_line\n";
    const SessionConfig cfg = loadSessionConfig(cfg_path);
    EXPECT_EQ(cfg.estimator.markers_method, StraightLineMethod::kId);

    // The node runs it on a simulated straight walk and publishes its poses on its channel.
    const sim::Scenario sc(scenarioFor("straight_20m", cfg), 1, 1700000000000000);
    const std::string log = (dir / "walk.lcmlog").string();
    LogWriter w(log);
    int64_t now = 0;
    std::map<std::string, int64_t> published;
    std::map<std::string, cart_pose_t> last;
    EstimatorNode node(cfg.estimator, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) {
      ++published[ch];
      if (auto m = decode<cart_pose_t>(b.data(), b.size())) last[ch] = *m;
      w.write(now, ch, b);
    });
    int64_t encoders = 0;
    for (const SimEvent& e : simEvents(sc, kSimAll, 1.0)) {
      now = e.utime;
      encoders += e.channel == channels::kEncoders;
      w.write(e.utime, e.channel, e.bytes);
      node.handle(e.channel, e.bytes.data(), e.bytes.size());
    }
    node.flush();
    w.close();
    ASSERT_GT(encoders, 1000);
    EXPECT_EQ(published[channel], encoders);
    ASSERT_TRUE(last.count(channel));
    EXPECT_EQ(last[channel].method, static_cast<int>(StraightLineMethod::kId));
    // Its distance is the mean wheel travel: odometry's distance to rounding (1e-9 m).
    EXPECT_NEAR(last[channel].distance_m, last[channels::find("CART_POSE_ODOM")->name].distance_m, 1e-9);
    // Its own counter reaches STATUS; the world markers were placed with its pose.
    bool counted = false;
    for (const auto& [k, v] : node.counters()) counted |= (k == "straight_line_samples" && v == encoders);
    EXPECT_TRUE(counted);

    // eval reads its channel and scores it as a straight-path method (Eq. 6), like foot and odom.
    const eval::SessionData d = eval::readSession(log);
    ASSERT_EQ(d.poses.count(StraightLineMethod::kId), 1u);
    EXPECT_EQ(d.unknown_channels.count(channel), 0u);
    const eval::SessionResult r = eval::evaluate(d, {});
    bool scored = false;
    for (const auto& m : r.methods) {
      if (m.method != StraightLineMethod::kId) continue;
      scored = m.valid && std::isfinite(m.forward_err_pct) && std::abs(m.forward_err_pct) < 5.0;
    }
    EXPECT_TRUE(scored) << "forward error of the straight-line method within 5 % of 20 m";
  }
  // Gone with its scope.
  EXPECT_FALSE(channels::isMocart(channel));
  EXPECT_EQ(methodByName("straight_line"), nullptr);
  std::filesystem::remove_all(dir);
}

TEST(Registry, TheReadmesChannelTableIsTheGeneratedOne) {
  std::ifstream in(std::string(MOCART_SOURCE_DIR) + "/lcmtypes/README.md");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::string open = "<!-- channels: mocart-channels --markdown -->\n", close = "<!-- /channels -->";
  const size_t a = doc.find(open), b = doc.find(close);
  ASSERT_NE(a, std::string::npos) << "lcmtypes/README.md has no generated channel table";
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(doc.substr(a + open.size(), b - a - open.size()), channels::markdownTable())
      << "regenerate it: build/bin/mocart-channels --markdown";
  // Every row names its channel and type as lcmtypes/ defines them.
  for (const channels::Info& c : channels::all()) {
    const std::string type = c.type.substr(c.type.find('.') + 1);
    EXPECT_NE(wire::layoutByName(type), nullptr) << c.name << ": " << type;
  }
}

TEST(Registry, TheJsonTableHasEveryChannel) {
  const std::string j = channels::json();
  for (const channels::Info& c : channels::all())
    EXPECT_NE(j.find("\"name\": \"" + c.name + "\""), std::string::npos) << c.name;
}

TEST(Registry, TheJsonTableHasEveryMethodWithItsColour) {
  const auto j = nlohmann::json::parse(channels::json());
  ASSERT_EQ(j.at("methods").size(), methods().size());
  size_t k = 0;
  for (const MethodInfo& m : methods()) {
    const auto& row = j.at("methods").at(k++);
    EXPECT_EQ(row.at("name"), m.name);
    EXPECT_EQ(row.at("channel"), m.channel);
    EXPECT_EQ(row.at("id"), static_cast<int>(m.id));
    EXPECT_EQ(row.at("colour"), nlohmann::json::array({m.colour.r, m.colour.g, m.colour.b})) << m.name;
    EXPECT_EQ(row.at("offline_only"), m.offline_only) << m.name;
  }
}

TEST(Registry, NumberedChannelsCarryTheirSequenceNumberAfterUtime) {
  int numbered = 0;
  for (const channels::Info& c : channels::all()) {
    const std::string type = c.type.substr(c.type.find('.') + 1);
    const wire::Layout* l = wire::layoutByName(type);
    ASSERT_NE(l, nullptr) << type;
    EXPECT_NE(wire::fingerprintOf(type), 0u) << type;
    if (!c.numbered) continue;
    ++numbered;
    ASSERT_GE(l->fields.size(), 2u);
    EXPECT_EQ(l->fields[0].name, "utime") << c.name;
    EXPECT_EQ(l->fields[1].name, "seq") << c.name;
    EXPECT_EQ(l->fields[1].kind, wire::Kind::kI64) << c.name;
    EXPECT_TRUE(typeCarriesSeq(wire::fingerprintOf(type))) << c.name;
  }
  // Every input and every method's poses, plus MOCAP_LAYOUT and the legacy MOCAP, MARKERS_WORLD and
  // MARKERS_WORLD_SMOOTHED with their _POINTS and _LAYOUT channels, GROUND_TRUTH and the three RAW_* channels, and
  // VIBRATION, VIBRATION_SMOOTHED.
  EXPECT_EQ(numbered, kNumStreams + static_cast<int>(methods().size()) + 2 + 6 + 4 + 2);
  EXPECT_FALSE(typeCarriesSeq(wire::fingerprintOf("estimator_ack_t")));  // its seq is the input's, not its own
  EXPECT_FALSE(typeCarriesSeq(wire::fingerprintOf("recorder_status_t")));
}
