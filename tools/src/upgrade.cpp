// mocart-upgrade: a log with the old marker channels (MOCAP, MARKERS_WORLD, MARKERS_WORLD_SMOOTHED) rewritten with
// the compact ones, every other event copied; written in log chunks, or plain with --no-chunks (for tools that read
// LCM logs themselves). Logic: mocart/tools/upgrade.hpp.
#include "mocart/tools/upgrade.hpp"
#include "mocart/cli.hpp"
#include "mocart/logio.hpp"

#include <spdlog/spdlog.h>

int main(int argc, char** argv) {
  CLI::App app{"mocart-upgrade: a log's old marker channels rewritten in the compact form"};
  std::string in, out;
  bool no_chunks = false;
  app.add_option("input", in, "LCM log (any mocart log)")->required()->check(CLI::ExistingFile);
  app.add_option("-o,--out", out, "output LCM log")->required();
  app.add_flag("--no-chunks", no_chunks,
               "write every event as an event of its own (a plain LCM log), not packed in LOG_CHUNK events");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-upgrade");
  return mocart::guardedMain([&] {
    mocart::LogReader r(in);
    mocart::LogWriter::Options wo;
    wo.chunks = !no_chunks;
    mocart::LogWriter w(out, wo);
    const auto s = mocart::tools::upgrade::run(r, w);
    spdlog::info("{} -> {}: {} events, {} copied as they were", in, out, s.events, s.copied);
    for (const auto& [ch, n] : s.upgraded) spdlog::info("{}: {} frames rewritten as {}_POINTS", ch, n, ch);
    for (const auto& [ch, n] : s.layouts) spdlog::info("{}: {} layouts", ch, n);
    for (const auto& [ch, n] : s.undecodable) spdlog::warn("{}: {} messages do not decode: copied as they were", ch, n);
    if (s.out_of_range) spdlog::warn("{} positions beyond +-2,147 m of the cart written as not seen", s.out_of_range);
    if (!s.damage.empty()) spdlog::warn("input damaged: {}", s.damage);
    return mocart::kExitOk;
  });
}
