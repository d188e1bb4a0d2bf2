// Shared by the tests of the session-file writers: a written file loads back to the values it was written from.
#pragma once

#include "mocart/config_table.hpp"

#include <yaml-cpp/yaml.h>

#include <fstream>
#include <string>
#include <vector>

namespace mocart::test {

/// The dotted keys a session file's tree sets (its leaves: scalars and lists).
inline void configLeaves(const YAML::Node& n, const std::string& path, std::vector<std::string>& out) {
  if (n.IsMap()) {
    for (const auto& kv : n)
      configLeaves(kv.second, path.empty() ? kv.first.Scalar() : path + "." + kv.first.Scalar(), out);
    return;
  }
  out.push_back(path);
}

/// Writes a session file's text to `file`, loads it, and compares every key the text sets with what `expected`
/// holds (by the table, config::valueOf): the differences, one line each ("" = none). `keys` gets their number.
inline std::string writtenKeysDiffer(const std::string& text, const std::string& file, const SessionConfig& expected,
                                     size_t* keys = nullptr) {
  {
    std::ofstream o(file);
    o << text;
  }
  const SessionConfig loaded = loadSessionConfig(file);
  std::vector<std::string> ks;
  configLeaves(YAML::Load(text), "", ks);
  std::string diff;
  for (const std::string& k : ks) {
    if (!config::find(k)) {
      diff += k + ": not a key of the table\n";
      continue;
    }
    const std::string a = YAML::Dump(config::valueOf(loaded, k)), b = YAML::Dump(config::valueOf(expected, k));
    if (a != b) diff += k + ": loads as " + a + ", was written from " + b + "\n";
  }
  if (keys) *keys = ks.size();
  return diff;
}

}  // namespace mocart::test
