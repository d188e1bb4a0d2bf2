// mocart-loginfo LOG [LOG...]: what logs hold: channels, counts, rates, time span, LCM type fingerprints, damage,
// and, for logs written by mocart-record, the recording's metadata, its last status and its closing summary.
// Several logs are accounted for together: the files of one recording (split files) as one, and between two
// recordings (a recorder killed and restarted) the messages lost in the gap, per channel, from the sequence numbers.
// Channels that are not mocart's are listed, counted and otherwise skipped. The verdicts (losses, restarts,
// silences, crashes; clock offsets warned about) give the exit code: 1 if any. Logic: mocart/tools/loginfo.hpp.
#include "mocart/tools/loginfo.hpp"
#include "mocart/cli.hpp"
#include "mocart/progress.hpp"

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"mocart-loginfo: summary of LCM event logs (several: the files of one or more recordings)"};
  std::vector<std::string> logs;
  app.add_option("logs", logs, "LCM logs (any order: mocart-record logs are ordered by their metadata)")->required();
  mocart::tools::loginfo::Options opt;
  app.add_option("--clock-warn-us", opt.clock_warn_us,
                 "warn about a process whose clock is further than this from the reference's, us (default 2000)")
      ->check(CLI::Range(int64_t{0}, int64_t{1000000000}));
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-loginfo");
  return mocart::guardedMain([&] {
    mocart::Progress progress("loginfo", 0, "MB");
    opt.on_progress = [&](int64_t done, int64_t total) {
      progress.setTotal(static_cast<double>(total) / 1e6);
      progress.update(static_cast<double>(done) / 1e6);
    };
    const auto report = mocart::tools::loginfo::summarize(logs, opt);
    progress.finish();
    std::fputs(mocart::tools::loginfo::render(report).c_str(), stdout);
    return mocart::tools::loginfo::exitCode(report);
  });
}
