// A session log read for the evaluation: its poses, the reference's poses and SESSION_INFO (analysis/evaluation.hpp).
#pragma once

#include "mocart/analysis/evaluation.hpp"

#include <string>

namespace mocart::eval {

/// Reads a log. Throws std::runtime_error if it cannot be opened.
SessionData readSession(const std::string& path);

}  // namespace mocart::eval
