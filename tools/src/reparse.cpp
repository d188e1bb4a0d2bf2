// mocart-reparse: re-parses raw captures (RAW_GYRO, RAW_ENCODERS, RAW_MOCAP) in a log with the drivers' decoders, as
// configured, and writes the sensor messages they give (protocol/reparse.hpp). With the configuration of the live
// run, the result is identical to the live messages (tests/integration/gyro_pty.sh checks this).
#include "reparse.hpp"

#include "mocart/cli.hpp"

#include <spdlog/spdlog.h>

int main(int argc, char** argv) {
  CLI::App app{"mocart-reparse: sensor messages from the raw captures in a log"};
  std::string in, out, config_path;
  app.add_option("input", in, "log with RAW_* channels")->required()->check(CLI::ExistingFile);
  app.add_option("-o,--out", out, "output log (the re-parsed sensor messages)")->required();
  app.add_option("--config", config_path, "session config of the capture (drivers.* sections)")
      ->check(CLI::ExistingFile);
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-reparse");
  return mocart::guardedMain([&] {
    const auto cfg = mocart::loadSessionConfig(config_path);
    mocart::LogReader r(in);
    mocart::LogWriter w(out);
    const auto n = mocart::tools::reparse(cfg, r, w);
    spdlog::info("{} raw captures -> {} sensor messages{}", n.raws, n.written,
                 n.bad ? ", " + std::to_string(n.bad) + " undecodable raw messages skipped" : std::string());
    if (!r.damageReport().empty()) spdlog::warn("input damaged: {}", r.damageReport());
    return mocart::kExitOk;
  });
}
