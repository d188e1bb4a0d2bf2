// Session configuration (YAML). One plain struct per component lives in core with its defaults; this layer reads a
// file into them and validates. Any error stops the program at start with the file, the key and what was expected;
// unknown keys are errors too (a typo must not silently fall back to a default).
#pragma once

#include "mocart/core/estimator.hpp"
#include "mocart/device_config.hpp"
#include "mocart/sim/scenario.hpp"

#include <stdexcept>
#include <string>

namespace mocart {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& key, const std::string& what)
      : std::runtime_error(file + ": key '" + key + "': " + what), file_(file), key_(key) {}
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_, key_;
};

/// The whole session file. An empty path gives the built-in defaults.
struct SessionConfig {
  EstimatorConfig estimator;
  sim::ScenarioConfig sim;  ///< error models and motion (scenario name and path come from the command line)
  DriversConfig drivers;    ///< real device backends
  std::string lcm_url;      ///< "" = LCM's default (or $LCM_DEFAULT_URL)
  std::string source_file;  ///< where it was read from ("" = defaults)
};

/// Reads and validates a session file. Throws ConfigError. A key under an old name (config::movedKeys) is read into
/// its new place with a warning (spdlog); the old and the new name both given is a ConfigError.
SessionConfig loadSessionConfig(const std::string& path);

/// Applies the session's error models and geometry to a named scenario (sim::namedScenario). Throws ConfigError
/// for an unknown scenario name, naming the option.
sim::ScenarioConfig scenarioFor(const std::string& name, const SessionConfig& session,
                                const std::string& waypoints_file = "");

}  // namespace mocart
