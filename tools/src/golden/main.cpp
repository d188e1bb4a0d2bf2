// mocart-golden: the golden regression (golden.hpp). --check compares against the committed fingerprint, --write
// rewrites it (then explain the diff in the commit).
#include "golden.hpp"
#include "mocart/cli.hpp"
#include "mocart/progress.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <thread>

int main(int argc, char** argv) {
  CLI::App app{"mocart-golden: fingerprint fixed simulated sessions and compare with the committed one"};
  std::string check, write, values, config_path;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  app.add_option("--check", check, "committed fingerprint to compare with (exit 1 on any difference)");
  app.add_option("--write", write, "write the fingerprint here");
  app.add_option("--values", values,
                 "the values file (CSV: every method's error against the truth per session): compared with --check, "
                 "written with --write; on a difference it prints which values moved and by how much");
  app.add_option("--config", config_path, "session config (YAML)")->check(CLI::ExistingFile);
  app.add_option("-j,--threads", threads, "sessions run in parallel");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-golden");
  return mocart::guardedMain([&] {
    const auto cfg = mocart::loadSessionConfig(config_path);
    const auto sessions = mocart::golden::defaultSessions();
    mocart::Progress progress("golden", static_cast<double>(sessions.size()), "sessions");
    const auto prints =
        mocart::golden::fingerprintAll(sessions, cfg, threads, [&](int done, int) { progress.update(done); });
    progress.finish();
    const std::string text =
        "# mocart golden fingerprint: scenario seed, then per channel / final pose / counters\n" + prints.lines;
    int rc = mocart::kExitOk;
    if (!values.empty() && (!check.empty() || !write.empty()))
      rc = mocart::golden::writeOrCheckValues(prints.values, values, !write.empty());
    const int hashes = mocart::golden::writeOrCheck(text, check, write);
    return hashes != mocart::kExitOk ? hashes : rc;
  });
}
