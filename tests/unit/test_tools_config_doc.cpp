// docs/config.md is generated from the table of parameters (mocart-config --doc): the checked-in file must be it.
#include "mocart/config_table.hpp"
#include "mocart/tools/config_doc.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

TEST(ConfigDoc, TheCheckedInDocsAreTheGeneratedOnes) {
  std::ifstream in(MOCART_SOURCE_DIR "/docs/config.md");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string file = ss.str(), generated = mocart::tools::config_doc::markdown();
  if (file == generated) return;
  // The first line that differs, not two whole files.
  std::istringstream a(file), b(generated);
  std::string la, lb;
  int line = 0;
  while (true) {
    ++line;
    const bool ga = static_cast<bool>(std::getline(a, la)), gb = static_cast<bool>(std::getline(b, lb));
    if (!ga || !gb || la != lb) break;
  }
  ADD_FAILURE() << "docs/config.md is not what the table of parameters generates; run\n"
                << "  build/bin/mocart-config --doc > docs/config.md\n"
                << "first difference at line " << line << ":\n  file:      " << la << "\n  generated: " << lb;
}

TEST(ConfigDoc, EveryKeyAndSectionIsInTheDocs) {
  const std::string doc = mocart::tools::config_doc::markdown();
  for (const auto& p : mocart::config::params()) {
    EXPECT_NE(doc.find("| `" + p.key + "` |"), std::string::npos) << p.key;
    EXPECT_FALSE(p.doc.empty()) << p.key << " has no documentation";
    const size_t dot = p.key.rfind('.');
    bool has_section = false;
    for (const auto& s : mocart::config::sections()) has_section = has_section || s.path == p.key.substr(0, dot);
    EXPECT_TRUE(has_section) << p.key << ": its section is not in config::sections()";
  }
}
