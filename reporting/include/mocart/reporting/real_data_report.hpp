// The real-data sections of the report (records in mocart/analysis/real_data.hpp): a table per section in markdown and
// plain text, and the same figures in JSON. A skipped dataset is a line, so an absent file is never a silent gap.
#pragma once

#include "mocart/analysis/real_data.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace mocart::eval {

std::string realDataMarkdown(const std::vector<tools::real_data::Section>& sections);
std::string realDataText(const std::vector<tools::real_data::Section>& sections);
nlohmann::json realDataJson(const std::vector<tools::real_data::Section>& sections);

}  // namespace mocart::eval
