// The tools' channel filters: a regex from the command line, mocart::ConfigError (exit code 2) if it is not one.
#pragma once

#include <regex>
#include <string>

namespace mocart::tools {

/// The regex re; option names the command-line option it came from (for the message).
std::regex channelRegex(const std::string& re, const std::string& option);

}  // namespace mocart::tools
