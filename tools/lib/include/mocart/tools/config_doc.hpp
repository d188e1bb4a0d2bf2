// mocart-config's logic: docs/config.md generated from the table of parameters (mocart/config_table.hpp): a short
// hand-written preamble here, then each section's notes and a table of its keys with their defaults (the values of
// a default-constructed SessionConfig), valid ranges, units and meaning.
#pragma once

#include <string>

namespace mocart::tools::config_doc {

/// The whole of docs/config.md.
std::string markdown();

}  // namespace mocart::tools::config_doc
