// libFuzzer target for the case loader (scripts/fuzz.sh): any bytes either load or give a
// CaseError; nothing else may escape, crash or trip the sanitizers. A case that loads must
// also survive its own round trip: caseToToml() reads back to the same text. Lines that start
// with "#set " (TOML comments, so the document is unchanged) are passed as --set overrides,
// so that the overrides, the ones of generated elements included, are fuzzed too.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "case/case_loader.hpp"
#include "case/case_writer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  for (std::size_t start = 0; start < text.size() && overrides.size() < 16;) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    const std::string_view line = text.substr(start, end - start);
    if (line.starts_with("#set ")) overrides.emplace_back(line.substr(5));
    start = end + 1;
  }
  greenmps::CaseConfig config;
  try {
    config = greenmps::loadCaseFromString(text, "fuzz.toml", overrides);
  } catch (const greenmps::CaseError&) {
    return 0;  // refused with FILE:LINE: message: the expected outcome for most inputs
  }
  const std::string as_run = greenmps::caseToToml(config);
  try {
    const std::string again = greenmps::caseToToml(greenmps::loadCaseFromString(as_run, "as-run"));
    if (again != as_run) {
      std::fprintf(stderr, "case as run does not read back to itself:\n%s\n---\n%s\n",
                   as_run.c_str(), again.c_str());
      std::abort();
    }
  } catch (const greenmps::CaseError& e) {
    std::fprintf(stderr, "case as run is refused: %s\n%s\n", e.what(), as_run.c_str());
    std::abort();
  }
  return 0;
}
