// mocart-channels: the one channel table (mocart/channels.hpp) as lcmtypes/README.md's Markdown table (--markdown)
// or as JSON for the Python tools (--json FILE; the build writes build/lcmtypes/gen/mocart_channels.json).
#include "mocart/channels.hpp"
#include "mocart/cli.hpp"

#include <fstream>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"mocart-channels: every mocart channel, its type, publisher and rate, from the one table"};
  bool markdown = false;
  std::string json;
  app.add_flag("--markdown", markdown, "print lcmtypes/README.md's channel table");
  app.add_option("--json", json, "write the table as JSON to this file");
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-channels");
  return mocart::guardedMain([&] {
    if (markdown) std::cout << mocart::channels::markdownTable();
    if (!json.empty()) {
      std::ofstream out(json);
      out << mocart::channels::json();
      if (!out.flush()) throw std::runtime_error("cannot write " + json);
    }
    return mocart::kExitOk;
  });
}
