// Writes a CaseConfig back as TOML: the case as run (every key, defaults filled in), which
// the loader reads back into an equal CaseConfig.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "case/case_config.hpp"

namespace greenmps {

/// The case as run: a TOML document with every key, defaults filled in, that loadCase reads
/// back into an equal CaseConfig.
std::string caseToToml(const CaseConfig& config);

/// The [method] keys whose values differ from the defaults (Method{}), as caseToToml
/// writes them ("surface_band = 0.01", in its order): what `check` lists as the method's
/// departures from the paper's choices and the documented defaults.
std::vector<std::string> methodChanges(const Method& method);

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
