// The session config loader on an arbitrary file: it loads, or throws ConfigError naming the file and a key.
// Anything else escaping (a yaml-cpp exception, std::out_of_range, ...) is a finding.
#include "fuzz_input.hpp"
#include "mocart/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = mocart::fuzz::writeTemp(data, size, ".yaml");
  try {
    const mocart::SessionConfig c = mocart::loadSessionConfig(path);
    FUZZ_CHECK(c.estimator.reorder_window_s >= 0 && c.estimator.reorder_window_s <= 60);
    FUZZ_CHECK(c.estimator.stale_timeout_s > 0 && c.estimator.stale_timeout_s <= 3600);
  } catch (const mocart::ConfigError& e) {
    FUZZ_CHECK(e.file() == path);
    FUZZ_CHECK(!e.key().empty());
  }
  return 0;
}
