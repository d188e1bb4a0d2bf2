// Test files' paths: a temporary folder, and the project's shared data folder.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace mocart::test {

/// The project's shared data folder: reference-only files are read from there, never copied (its MANIFEST.md).
/// $MOCART_SHARED_DATA when set, else ../shared/data beside the checkout; "" if that is absent (the tests that need it
/// GTEST_SKIP). A MOCART_SHARED_DATA without MANIFEST.md throws (the test fails: a wrong path is not a skip). The same
/// rule as tests/integration/lib.sh's SHARED_DATA.
inline std::string sharedDataDir() {
  if (const char* env = std::getenv("MOCART_SHARED_DATA"); env && *env) {
    if (!std::filesystem::exists(std::string(env) + "/MANIFEST.md"))
      throw std::runtime_error(std::string("MOCART_SHARED_DATA=") + env + " has no MANIFEST.md");
    return env;
  }
  const std::string beside = MOCART_SOURCE_DIR "/../shared/data";
  return std::filesystem::exists(beside + "/MANIFEST.md") ? beside : "";
}

class TempDir {
 public:
  TempDir() {
    char name[] = "/tmp/mocart_tools_XXXXXX";
    path_ = mkdtemp(name);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

}  // namespace mocart::test
