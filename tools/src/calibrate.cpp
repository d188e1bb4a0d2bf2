// mocart-calibrate: the cart's wheel geometry and yaw gyro from recorded sessions, written as a session file's `cart:`
// and `gyro:` sections, with a before/after table on stdout. Logic: mocart/tools/calibrate.hpp; docs/tools.md.
#include "mocart/tools/calibrate.hpp"
#include "mocart/cli.hpp"
#include "mocart/config.hpp"
#include "mocart/progress.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

int main(int argc, char** argv) {
  CLI::App app{"mocart-calibrate: wheel geometry and gyro from recorded sessions (UMBmark, straight, turns, Allan)"};
  mocart::tools::calibrate::Request req;
  std::string out;
  app.add_option("--loop", req.loops, "closed CW/CCW runs: wheel-diameter ratio and wheelbase (UMBmark)");
  app.add_option("--straight", req.straights, "straight runs: distance scale (length: --length or GROUND_TRUTH)");
  app.add_option("--length", req.straight_length_m, "known length of the straight runs, m (default: GROUND_TRUTH)");
  app.add_option("--turns", req.turns, "closed runs (360 deg x n) or GROUND_TRUTH: gyro scale");
  app.add_option("--still", req.still, "a standstill: gyro Allan deviation (ARW, bias instability, RRW)");
  app.add_option("--reference", req.reference, "runs with a reference trajectory (GROUND_TRUTH): wheels and gyro");
  app.add_flag("--closed", req.assume_closed, "loops/turns without SESSION_INFO or GROUND_TRUTH are closed paths");
  app.add_option("--base", req.base, "session file: the nominal parameters, and the sections kept in the output");
  app.add_option("--allan-csv", req.allan_csv, "write the Allan deviation as CSV");
  app.add_option("--allan-png", req.allan_png, "write the Allan deviation plot (PNG)");
  app.add_option("-o,--out", out, "session file to write (cart: and gyro:)")->required();
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-calibrate");
  return mocart::guardedMain([&] {
    mocart::Progress progress("calibrate", 0, "steps");
    req.on_progress = [&](int done, int total) {
      progress.setTotal(total);
      progress.update(done);
    };
    const auto res = mocart::tools::calibrate::run(req);
    progress.finish();
    std::string base_text;
    if (!req.base.empty()) {
      std::ifstream b(req.base);
      std::stringstream ss;
      ss << b.rdbuf();
      base_text = ss.str();
    }
    std::ofstream f(out);
    f << mocart::tools::calibrate::sessionYaml(res, base_text);
    if (!f.flush()) throw std::runtime_error("cannot write " + out);
    f.close();
    mocart::loadSessionConfig(out);  // what was written must load
    for (const auto& l : res.lines) std::printf("%s\n", l.c_str());
    std::printf("\nEnd errors (%% of the path / heading), nominal -> calibrated:\n%s", res.table.c_str());
    return mocart::kExitOk;
  });
}
