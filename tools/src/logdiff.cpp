// mocart-logdiff: are the messages on the given channels of two logs identical, byte for byte, in order?
// Exit 0 if they are, 1 if not (the first difference is printed), 2 on bad usage, 3 if a log cannot be read.
// --by-seq matches messages by their sequence number instead (mocart types that carry one): every message present
// in both must be identical; messages missing from B (lost on the way to a recorder) are counted and allowed up
// to --max-missing. Logic: mocart/tools/logdiff.hpp.
#include "mocart/tools/logdiff.hpp"
#include "mocart/cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"mocart-logdiff: compare the messages of two logs channel by channel"};
  std::string a, b;
  mocart::tools::logdiff::Options opt;
  app.add_option("a", a, "first log")->required();
  app.add_option("b", b, "second log")->required();
  app.add_option("-c,--channels", opt.channels, "compare only channels matching this regex");
  app.add_flag("--by-seq", opt.by_seq, "match messages by sequence number; count messages missing from B");
  app.add_option("--max-missing", opt.max_missing, "with --by-seq: messages B may lack in all");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-logdiff");
  return mocart::guardedMain([&] {
    const auto verdict = mocart::tools::logdiff::compareLogs(a, b, opt);
    mocart::tools::logdiff::report(verdict, opt);
    return verdict.same ? mocart::kExitOk : mocart::kExitFailed;
  });
}
