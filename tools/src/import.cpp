// mocart-import LOG -o OUT.log --session OUT.yaml: a foreign robot's LCM log (the MBot 2017 with OptiTrack, the
// Maebot 2016; shared/data/MANIFEST.md) as a mocart session (ENCODERS, GYRO, GROUND_TRUTH, SESSION_INFO) and a
// session file with the robot's geometry, for mocart-offline --config and mocart-eval. Logic: mocart/tools/import.hpp.
#include "mocart/tools/import.hpp"
#include "mocart/cli.hpp"
#include "mocart/logio.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

int main(int argc, char** argv) {
  CLI::App app{"mocart-import: a foreign robot's LCM log (MBot 2017, Maebot 2016) into a mocart session"};
  std::string in, out, session;
  mocart::tools::import::Options opt;
  app.add_option("input", in, "foreign LCM log")->required();
  app.add_option("-o,--out", out, "mocart session log to write")->required();
  app.add_option("--session", session, "session file (YAML) to write: the robot's cart geometry and inputs");
  app.add_option("--scenario", opt.scenario, "SESSION_INFO scenario name (default: robot/file name)");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-import");
  return mocart::guardedMain([&] {
    const auto* robot = mocart::tools::import::detectRobot(in);
    if (!robot) throw mocart::InputError(in + ": neither MBOT_ENCODERS nor MAEBOT_ENCODERS: not a known robot's log");
    mocart::LogReader reader(in);
    mocart::LogWriter writer(out);
    const auto stats = mocart::tools::import::run(reader, writer, *robot, opt);
    if (!session.empty()) {
      std::ofstream f(session);
      f << mocart::tools::import::sessionYaml(*robot, in);
      if (!f.flush()) throw std::runtime_error("cannot write the session file " + session);
    }
    std::fputs(mocart::tools::import::report(stats).c_str(), stderr);
    return mocart::kExitOk;
  });
}
