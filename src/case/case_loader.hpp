// Reads a TOML case file into a CaseConfig, strictly: every key is consumed or reported,
// and every error names FILE:LINE before any compute starts.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "case/case_config.hpp"
#include "case/case_error.hpp"

namespace greenmps {

/// Loads `path` and applies `overrides` ("dotted.key=VALUE", VALUE in TOML syntax, a bare
/// word taken as a string), then validates. Throws CaseError.
CaseConfig loadCase(const std::string& path, const std::vector<std::string>& overrides = {});

/// Same, from text; `source_name` is used as FILE in messages.
CaseConfig loadCaseFromString(std::string_view text, const std::string& source_name,
                              const std::vector<std::string>& overrides = {});

}  // namespace greenmps
