#include "mocart/io/regex.hpp"

#include "mocart/config.hpp"

namespace mocart::tools {

std::regex channelRegex(const std::string& re, const std::string& option) {
  try {
    return std::regex(re);
  } catch (const std::regex_error& e) {
    throw ConfigError("command line", option, "not a regex ('" + re + "'): " + e.what());
  }
}

}  // namespace mocart::tools
