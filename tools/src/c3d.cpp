// mocart-c3d info FILE | to-intel IN OUT | dump FILE: C3D files of every processor type (Intel, DEC, SGI/MIPS).
// info: what the file holds as mocart reads it; to-intel: an Intel copy for tools that refuse DEC or MIPS files
// (ezc3d 1.7.2 refuses MIPS); dump: every frame as mocart reads it. Logic: mocart/io/c3d.hpp.
#include "mocart/io/c3d.hpp"
#include "mocart/cli.hpp"

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"mocart-c3d: C3D files of every processor type (Intel, DEC, SGI/MIPS)"};
  app.require_subcommand(1);
  std::string file, in, out;
  auto* info = app.add_subcommand("info", "processor, frames, rate, markers and events of a C3D file");
  info->add_option("file", file, "C3D file")->required();
  auto* conv = app.add_subcommand("to-intel", "rewrite a DEC or SGI/MIPS C3D file as an Intel one");
  conv->add_option("in", in, "C3D file (any processor)")->required();
  conv->add_option("out", out, "Intel C3D file to write")->required();
  auto* dump = app.add_subcommand("dump", "every frame and marker as mocart reads it (metres, full precision)");
  dump->add_option("file", file, "C3D file")->required();
  MOCART_PARSE(app, argc, argv);
  mocart::setupLogging("mocart-c3d");
  return mocart::guardedMain([&] {
    namespace t = mocart::tools::c3dtool;
    if (*info) std::fputs(t::info(file).c_str(), stdout);
    if (*conv) std::fputs(t::toIntel(in, out).c_str(), stdout);
    if (*dump) std::fputs(t::dump(file).c_str(), stdout);
    return mocart::kExitOk;
  });
}
