// mocart-import INPUT -o OUT.lcmlog [--session OUT.yaml]: a log from outside mocart as a mocart session for
// mocart-offline --config and mocart-eval (docs/real_data.md): a foreign robot's LCM log (the MBot 2017 with OptiTrack,
// the Maebot 2016), a ROS 1 bag (recognised by its "#ROSBAG V2.0" magic; read with .venv's python and the rosbags
// library), or a marker file (.c3d, .trc) as MOCAP frames. Any other LCM log: its channels are listed and refused.
// Logic: mocart/io/import.hpp.
#include "mocart/io/import.hpp"
#include "mocart/cli.hpp"

#include <cstdio>
#include <cstdlib>

namespace {

namespace imp = mocart::tools::import;

void addBagOptions(CLI::App& app, imp::BagOptions& bag) {
  auto* g = app.add_option_group("ROS 1 bag");
  g->add_option("--imu-topic", bag.imu_topic, "sensor_msgs/Imu topic")->capture_default_str();
  g->add_option("--odom-topic", bag.odom_topic, "nav_msgs/Odometry topic (wheel odometry)")->capture_default_str();
  g->add_option("--fix-topic", bag.fix_topic, "sensor_msgs/NavSatFix topic (the reference)")->capture_default_str();
  g->add_option("--imu-yaw-axis", bag.imu_yaw_axis, "angular_velocity component that is the yaw rate: 0 x, 1 y, 2 z")
      ->check(CLI::Range(0, 2))
      ->capture_default_str();
  g->add_option("--imu-yaw-sign", bag.imu_yaw_sign, "+1 or -1: sign making that component CCW about up")
      ->check(CLI::IsMember({-1.0, 1.0}))
      ->capture_default_str();
  g->add_option("--from-s", bag.from_s,
                "import from this many seconds after the bag's start (e.g. a standstill, for the gyro's bias)")
      ->check(CLI::NonNegativeNumber);
}

void addMarkerOptions(CLI::App& app, imp::MarkerImportOptions& mk) {
  auto* g = app.add_option_group("marker file");
  g->add_option("--up", mk.up, "the file's up axis: x|y|z|-x|-y|-z (auto: z for C3D, y for TRC)")
      ->capture_default_str();
  g->add_option("--forward", mk.forward,
                "the cart's x: an axis, or walk (the feet's overall motion) (auto: walk for C3D, x for TRC)")
      ->capture_default_str();
  g->add_option("--left-markers", mk.left, "left foot marker labels, heel first (default: a known set)")
      ->delimiter(',');
  g->add_option("--right-markers", mk.right, "right foot marker labels, heel first")->delimiter(',');
  g->add_option("--stance-margin", mk.stance_margin_m,
                "m above the lowest foot marker that is still stance (default 0.015 C3D, 0.05 TRC)");
  g->add_flag("--still", mk.still, "the cart stood still (overground walk in a lab): GROUND_TRUTH at rest");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "mocart-import: a foreign log (MBot 2017 / Maebot 2016 LCM log, ROS 1 bag, C3D or TRC marker file) into a "
      "mocart session"};
  imp::FileImport req;
  app.add_option("input", req.in, "foreign log: LCM log, ROS 1 bag, .c3d or .trc")->required();
  app.add_option("-o,--out", req.out, "mocart session log to write")->required();
  app.add_option("--session", req.session, "session file (YAML) to write: geometry, inputs, foot markers");
  app.add_option("--scenario", req.lcm.scenario, "SESSION_INFO scenario name (default: kind/file name)");
  addBagOptions(app, req.bag);
  addMarkerOptions(app, req.markers);
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-import");
  const char* py = std::getenv("MOCART_PYTHON");
  req.python = py && *py ? py : MOCART_IMPORT_PYTHON;
  req.rosbag_dump = MOCART_ROSBAG_DUMP;
  return mocart::guardedMain([&] {
    std::fputs(imp::importFile(req).c_str(), stderr);
    return mocart::kExitOk;
  });
}
