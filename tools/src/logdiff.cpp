// mocart-logdiff: are the messages on the given channels of two logs identical, byte for byte, in order?
// Exit 0 if they are, 1 if not (the first difference is printed), 2 on bad usage.
#include "mocart/logio.hpp"
#include "mocart/process.hpp"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <map>
#include <regex>
#include <vector>

int main(int argc, char** argv) {
  CLI::App app{"mocart-logdiff: compare the messages of two logs channel by channel"};
  std::string a, b, channels_re = ".*";
  app.add_option("a", a, "first log")->required()->check(CLI::ExistingFile);
  app.add_option("b", b, "second log")->required()->check(CLI::ExistingFile);
  app.add_option("-c,--channels", channels_re, "compare only channels matching this regex");
  CLI11_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-logdiff");
  try {
    const std::regex re(channels_re);
    using Msgs = std::map<std::string, std::vector<std::vector<uint8_t>>>;
    auto load = [&](const std::string& path) {
      Msgs m;
      mocart::LogReader r(path);
      mocart::LogEvent ev;
      while (r.next(ev)) {
        if (std::regex_match(ev.channel, re)) m[ev.channel].push_back(ev.data);
      }
      if (!r.damageReport().empty()) spdlog::warn("{}: {}", path, r.damageReport());
      return m;
    };
    const Msgs ma = load(a), mb = load(b);
    bool same = true;
    std::map<std::string, bool> names;
    for (const auto& [k, v] : ma) names[k] = true;
    for (const auto& [k, v] : mb) names[k] = true;
    for (const auto& [ch, unused] : names) {
      (void)unused;
      const auto ia = ma.find(ch), ib = mb.find(ch);
      const size_t na = ia == ma.end() ? 0 : ia->second.size(), nb = ib == mb.end() ? 0 : ib->second.size();
      size_t first_diff = std::min(na, nb), differing = 0;
      for (size_t i = 0; i < std::min(na, nb); ++i) {
        if (ia->second[i] != ib->second[i]) {
          if (differing++ == 0) first_diff = i;
        }
      }
      if (na != nb || differing) {
        same = false;
        spdlog::error("{}: {} vs {} messages, {} differ, first difference at message {}", ch, na, nb, differing, first_diff);
      } else {
        spdlog::info("{}: {} messages identical", ch, na);
      }
    }
    if (names.empty()) spdlog::warn("no channel matches '{}'", channels_re);
    return same ? 0 : 1;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
}
