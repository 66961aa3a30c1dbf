// Reads a TOML case file into a CaseConfig, strictly: every key is consumed or reported,
// and every error names FILE:LINE before any compute starts.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "case_config.hpp"

namespace greenmps {

/// A bad case file or override. what() is the one-line "FILE:LINE: message".
class CaseError : public std::runtime_error {
 public:
  CaseError(const std::string& file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string message_;
};

/// Loads `path` and applies `overrides` ("dotted.key=VALUE", VALUE in TOML syntax, a bare
/// word taken as a string), then validates. Throws CaseError.
CaseConfig loadCase(const std::string& path, const std::vector<std::string>& overrides = {});

/// Same, from text; `source_name` is used as FILE in messages.
CaseConfig loadCaseFromString(std::string_view text, const std::string& source_name,
                              const std::vector<std::string>& overrides = {});

/// The case as run: a TOML document with every key, defaults filled in, that loadCase reads
/// back into an equal CaseConfig.
std::string caseToToml(const CaseConfig& config);

/// The [method] keys whose values differ from the defaults (MethodConfig{}), as caseToToml
/// writes them ("surface_band = 0.01", in its order): what `check` lists as the method's
/// departures from the paper's choices and the documented defaults.
std::vector<std::string> methodChanges(const MethodConfig& method);

/// The [[fluid]], [[body]] and [[probe]] elements of caseToToml, alone.
std::string elementsToToml(const std::vector<FluidRegion>& fluids, const std::vector<Body>& bodies,
                           const std::vector<ProbeConfig>& probes);

/// caseToToml without the case's description, which documents a run and changes none of it:
/// two runs are of the same case when these texts are equal (a study's member folders, a
/// checkpoint's resume).
std::string caseIdentityText(const CaseConfig& config);

/// A TOML basic string holding `s`: quotes, backslashes and control characters escaped.
std::string tomlString(std::string_view s);

}  // namespace greenmps
