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

/// A case as run (a run folder's case.toml, a checkpoint's case text), read with the defaults
/// in force when it was written: a text with no `measure` key predates it, and its elevation
/// probes read "highest", the only gauge there was (the default is "column" since). So a run or
/// a study member from before reads back as the case it ran, not as a case it did not.
CaseConfig loadCaseAsRun(std::string_view text, const std::string& source_name);

}  // namespace greenmps
