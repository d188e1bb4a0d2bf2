// mocart-offline: runs the estimator in-process over a log, as fast as it can, and writes a log with the
// estimator's channels added (any estimator channels already in the input are replaced).
#include "mocart/channels.hpp"
#include "mocart/config.hpp"
#include "mocart/estimator_node.hpp"
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <map>

int main(int argc, char** argv) {
  CLI::App app{"mocart-offline: the estimator over a log, no bus"};
  std::string in, out, config_path;
  bool keep = false;
  app.add_option("input", in, "input LCM log")->required()->check(CLI::ExistingFile);
  app.add_option("-o,--out", out, "output LCM log (input + estimator channels)")->required();
  app.add_option("--config", config_path, "session config (YAML)")->check(CLI::ExistingFile);
  app.add_flag("--keep-estimator-channels", keep, "keep CART_POSE_*/MARKERS_WORLD/ESTIMATOR_ACK already in the input");
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-offline");
  return mocart::guardedMain([&] {
    const auto cfg = mocart::loadSessionConfig(config_path);
    mocart::LogReader reader(in);
    mocart::LogWriter writer(out);
    int64_t ts = 0;
    mocart::EstimatorNode node(
        cfg.estimator, [&](const std::string& ch, const std::vector<uint8_t>& b, int64_t) { writer.write(ts, ch, b); });
    std::map<std::string, int64_t> other, replaced;
    int64_t decode_errors = 0;
    const auto t0 = std::chrono::steady_clock::now();
    mocart::LogEvent ev;
    while (reader.next(ev)) {
      ts = ev.timestamp_us;
      if (!keep && mocart::channels::isEstimatorChannel(ev.channel.c_str())) {
        ++replaced[ev.channel];
        continue;
      }
      writer.write(ev.timestamp_us, ev.channel, ev.data);
      if (mocart::channels::isSensorChannel(ev.channel.c_str())) {
        if (!node.handle(ev.channel, ev.data.data(), ev.data.size())) ++decode_errors;
      } else {
        ++other[ev.channel];
      }
    }
    node.flush();
    writer.close();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    spdlog::info("{} -> {}: {} events in {:.2f} s ({:.0f} events/s), {} sensor messages, {} outputs", in, out,
                 reader.stats().events, secs, static_cast<double>(reader.stats().events) / std::max(secs, 1e-9),
                 node.handled(), node.published());
    for (const auto& [k, v] : replaced) spdlog::info("replaced {} earlier messages on {}", v, k);
    for (const auto& [k, v] : other) spdlog::info("passed through {} messages on {} (not an estimator input)", v, k);
    if (decode_errors) spdlog::warn("{} sensor messages could not be decoded and were skipped", decode_errors);
    std::string counters;
    for (const auto& [k, v] : node.counters()) {
      if (v) counters += " " + k + "=" + std::to_string(v);
    }
    spdlog::info("estimator counters:{}", counters);
    if (!reader.damageReport().empty()) spdlog::warn("input log damaged: {}", reader.damageReport());
    return 0;
  });
}
