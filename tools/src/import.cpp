// mocart-import INPUT -o OUT.lcmlog [--session OUT.yaml]: a log from outside mocart as a mocart session for
// mocart-offline --config and mocart-eval (docs/real_data.md): a foreign robot's LCM log (the MBot 2017 with OptiTrack,
// the Maebot 2016), a ROS 1 bag (recognised by its "#ROSBAG V2.0" magic; read with .venv's python and the rosbags
// library), or a marker file (.c3d, .trc) as MOCAP frames. Any other LCM log: its channels are listed and refused.
// Logic: mocart/tools/import.hpp.
#include "mocart/tools/import.hpp"
#include "marker_files.hpp"
#include "mocart/cli.hpp"
#include "mocart/logio.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
bool endsWith(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}
void writeFile(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f.flush()) throw std::runtime_error("cannot write the session file " + path);
}

}  // namespace

int main(int argc, char** argv) {
  namespace imp = mocart::tools::import;
  CLI::App app{
      "mocart-import: a foreign log (MBot 2017 / Maebot 2016 LCM log, ROS 1 bag, C3D or TRC marker file) into a "
      "mocart session"};
  std::string in, out, session;
  imp::Options opt;
  imp::BagOptions bag;
  imp::MarkerImportOptions mk;
  app.add_option("input", in, "foreign log: LCM log, ROS 1 bag, .c3d or .trc")->required();
  app.add_option("-o,--out", out, "mocart session log to write")->required();
  app.add_option("--session", session, "session file (YAML) to write: geometry, inputs, foot markers");
  app.add_option("--scenario", opt.scenario, "SESSION_INFO scenario name (default: kind/file name)");
  auto* g_bag = app.add_option_group("ROS 1 bag");
  g_bag->add_option("--imu-topic", bag.imu_topic, "sensor_msgs/Imu topic")->capture_default_str();
  g_bag->add_option("--odom-topic", bag.odom_topic, "nav_msgs/Odometry topic (wheel odometry)")->capture_default_str();
  g_bag->add_option("--fix-topic", bag.fix_topic, "sensor_msgs/NavSatFix topic (the reference)")->capture_default_str();
  g_bag
      ->add_option("--imu-yaw-axis", bag.imu_yaw_axis, "angular_velocity component that is the yaw rate: 0 x, 1 y, 2 z")
      ->check(CLI::Range(0, 2))
      ->capture_default_str();
  g_bag->add_option("--imu-yaw-sign", bag.imu_yaw_sign, "+1 or -1: sign making that component CCW about up")
      ->check(CLI::IsMember({-1.0, 1.0}))
      ->capture_default_str();
  g_bag
      ->add_option("--from-s", bag.from_s,
                   "import from this many seconds after the bag's start (e.g. a standstill, for the gyro's bias)")
      ->check(CLI::NonNegativeNumber);
  auto* g_mk = app.add_option_group("marker file");
  g_mk->add_option("--up", mk.up, "the file's up axis: x|y|z|-x|-y|-z (auto: z for C3D, y for TRC)")
      ->capture_default_str();
  g_mk->add_option("--forward", mk.forward,
                   "the cart's x: an axis, or walk (the feet's overall motion) (auto: walk for C3D, x for TRC)")
      ->capture_default_str();
  g_mk->add_option("--left-markers", mk.left, "left foot marker labels, heel first (default: a known set)")
      ->delimiter(',');
  g_mk->add_option("--right-markers", mk.right, "right foot marker labels, heel first")->delimiter(',');
  g_mk->add_option("--stance-margin", mk.stance_margin_m,
                   "m above the lowest foot marker that is still stance (default 0.015 C3D, 0.05 TRC)");
  g_mk->add_flag("--still", mk.still, "the cart stood still (overground walk in a lab): GROUND_TRUTH at rest");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-import");
  return mocart::guardedMain([&] {
    std::ifstream probe(in, std::ios::binary);
    if (!probe) throw mocart::InputError(in + ": cannot open");
    const std::string ext = lower(in);
    if (imp::isRosBag(in)) {
      bag.scenario = opt.scenario;
      const char* py = std::getenv("MOCART_PYTHON");
      const std::string dump = imp::dumpBag(py && *py ? py : MOCART_IMPORT_PYTHON, MOCART_ROSBAG_DUMP, in, bag);
      std::istringstream lines(dump);
      mocart::LogWriter writer(out);
      const auto stats = imp::importBagDump(lines, writer, bag, in);
      if (!session.empty()) writeFile(session, imp::bagSessionYaml(bag, in));
      std::fputs(imp::bagReport(stats, bag).c_str(), stderr);
      return mocart::kExitOk;
    }
    if (endsWith(ext, ".c3d") || endsWith(ext, ".trc")) {
      const bool c3d = endsWith(ext, ".c3d");
      mk.scenario = opt.scenario;
      mocart::drivers::MarkerFile f;
      try {
        f = c3d ? mocart::drivers::readC3d(in) : mocart::drivers::readTrc(in);
      } catch (const mocart::drivers::MarkerFileError& e) {
        throw mocart::InputError(e.what());
      }
      mocart::LogWriter writer(out);
      const auto stats = imp::importMarkers(f, c3d ? "c3d" : "trc", writer, mk, in);
      if (!session.empty()) writeFile(session, imp::markerSessionYaml(stats, in));
      std::fputs(imp::markerReport(stats).c_str(), stderr);
      return mocart::kExitOk;
    }
    const auto* robot = imp::detectRobot(in);
    if (!robot) throw mocart::InputError(imp::listUnknownLog(in) + "nothing imported");
    mocart::LogReader reader(in);
    mocart::LogWriter writer(out);
    const auto stats = imp::run(reader, writer, *robot, opt);
    if (!session.empty()) writeFile(session, imp::sessionYaml(*robot, in));
    std::fputs(imp::report(stats).c_str(), stderr);
    return mocart::kExitOk;
  });
}
