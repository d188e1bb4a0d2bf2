// Command-line parsing for every mocart program: the same exit codes everywhere (process.hpp's ExitCode).
#pragma once

#include "mocart/process.hpp"

#include <CLI/CLI.hpp>

#include <optional>

namespace mocart {

/// Parses the command line. nullopt: go on. Otherwise the program's exit code: kExitOk after --help or --version,
/// kExitUsage (with CLI11's message on stderr) for a bad command line.
inline std::optional<int> parseCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::Success& e) {
    app.exit(e);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
}

}  // namespace mocart

/// In a main: `MOCART_PARSE(app, argc, argv);` returns the exit code unless parsing says go on.
#define MOCART_PARSE(app, argc, argv)                                                                      \
  do {                                                                                                     \
    if (const auto mocart_parse_rc = ::mocart::parseCommandLine(app, argc, argv)) return *mocart_parse_rc; \
  } while (0)
