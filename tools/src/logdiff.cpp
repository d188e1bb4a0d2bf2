// mocart-logdiff: are the messages on the given channels of two logs identical, byte for byte, in order?
// Exit 0 if they are, 1 if not (the first difference is printed), 2 on bad usage.
// --by-seq matches messages by their sequence number instead (mocart types that carry one): every message present
// in both must be identical; messages missing from B (lost on the way to a recorder) are counted and allowed up
// to --max-missing.
#include "mocart/logio.hpp"
#include "mocart/process.hpp"
#include "mocart/seq.hpp"

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <map>
#include <regex>
#include <vector>

int main(int argc, char** argv) {
  CLI::App app{"mocart-logdiff: compare the messages of two logs channel by channel"};
  std::string a, b, channels_re = ".*";
  bool by_seq = false;
  int64_t max_missing = 0;
  app.add_option("a", a, "first log")->required()->check(CLI::ExistingFile);
  app.add_option("b", b, "second log")->required()->check(CLI::ExistingFile);
  app.add_option("-c,--channels", channels_re, "compare only channels matching this regex");
  app.add_flag("--by-seq", by_seq, "match messages by sequence number; count messages missing from B");
  app.add_option("--max-missing", max_missing, "with --by-seq: messages B may lack in all");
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
    if (by_seq) {
      auto seqOf = [](const std::vector<uint8_t>& d) { return mocart::messageSeq(d.data(), d.size()); };
      int64_t missing = 0, compared = 0, differ = 0, extra = 0;
      for (const auto& [ch, va] : ma) {
        std::map<int64_t, const std::vector<uint8_t>*> ia;
        for (const auto& d : va) ia[seqOf(d)] = &d;
        const auto it = mb.find(ch);
        size_t nb = 0;
        if (it != mb.end()) {
          nb = it->second.size();
          for (const auto& d : it->second) {
            const auto f = ia.find(seqOf(d));
            if (f == ia.end()) {
              ++extra;
              continue;
            }
            ++compared;
            if (*f->second != d) {
              if (differ++ < 3) spdlog::error("{}: message seq {} differs", ch, f->first);
            }
          }
        }
        const int64_t miss = static_cast<int64_t>(va.size()) - static_cast<int64_t>(nb);
        missing += std::max<int64_t>(0, miss);
        spdlog::info("{}: {} in A, {} in B{}", ch, va.size(), nb,
                     miss > 0 ? " (" + std::to_string(miss) + " missing from B)" : "");
      }
      spdlog::info("{} messages compared by sequence number: {} differ; {} missing from B; {} in B only", compared,
                   differ, missing, extra);
      return differ == 0 && extra == 0 && missing <= max_missing ? 0 : 1;
    }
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
        spdlog::error("{}: {} vs {} messages, {} differ, first difference at message {}", ch, na, nb, differing,
                      first_diff);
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
