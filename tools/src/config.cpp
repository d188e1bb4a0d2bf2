// mocart-config: the session file's table of parameters (mocart/config_table.hpp) as docs/config.md (--doc), or a
// check that a file is that text (--check docs/config.md). Logic: mocart/tools/config_doc.hpp.
#include "mocart/cli.hpp"
#include "mocart/tools/config_doc.hpp"

#include <fstream>
#include <iostream>
#include <sstream>

int main(int argc, char** argv) {
  CLI::App app{"mocart-config: the session file's keys, from the one table of parameters"};
  bool doc = false;
  std::string check;
  app.add_flag("--doc", doc, "print docs/config.md (mocart-config --doc > docs/config.md)");
  app.add_option("--check", check, "exit 1 unless this file is what --doc prints")->check(CLI::ExistingFile);
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-config");
  return mocart::guardedMain([&] {
    const std::string text = mocart::tools::config_doc::markdown();
    if (!check.empty()) {
      std::ifstream in(check);
      std::stringstream ss;
      ss << in.rdbuf();
      if (ss.str() != text) {
        std::cerr << check << " is not what mocart-config --doc prints: regenerate it\n";
        return mocart::kExitFailed;
      }
    }
    if (doc) std::cout << text;
    return mocart::kExitOk;
  });
}
