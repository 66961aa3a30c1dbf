// `greenmps report` (the Python report in tools/report) and `greenmps facts`, what the report
// reads from the C++ instead of copying it.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "case/case_loader.hpp"
#include "case/geometry.hpp"
#include "study/study.hpp"
#include "version.hpp"

namespace greenmps {

namespace fs = std::filesystem;

namespace {

/// SPEC §3's site: GreenWaterConfig's defaults, the event (h0, resolution) and the protection
/// apart. A run whose [green_water] differs in one of them is a site variant.
nlohmann::ordered_json siteDefaults() {
  const GreenWaterConfig g;
  return {{"h1", g.h1},
          {"tank_length", g.tank_length},
          {"tank_height", g.tank_height},
          {"reservoir_length", g.reservoir_length},
          {"structure_x", g.structure_x},
          {"deck_height", g.deck_height},
          {"b0", g.b0},
          {"a0_height", g.a0_height},
          {"a0_thickness", g.a0_thickness},
          {"wp0_x", g.wp0_x},
          {"c0_height", g.c0_height}};
}

/// The deck as built of a run folder: its case.toml's particles, the structure's top face.
nlohmann::ordered_json asBuilt(const std::string& dir) {
  const CaseConfig config = loadCase((fs::path(dir) / "case.toml").string());
  const Particles<2> p = buildParticles<2>(config);
  const GreenWaterAsBuilt built = greenWaterAsBuilt(config, p);
  return {{"deck_height", built.deck_height}};
}

}  // namespace

int runFacts(const std::vector<std::string>& dirs) {
  nlohmann::ordered_json j;
  j["green_water_defaults"] = siteDefaults();
  j["slat_angle"] = {{"horizontal", kSlatAngleHorizontal}, {"vertical", kSlatAngleVertical}};
  j["runs"] = nlohmann::ordered_json::object();
  for (const auto& d : dirs) {
    try {
      j["runs"][d] = {{"as_built", asBuilt(d)}};
    } catch (const std::exception& e) {
      std::fprintf(stderr, "greenmps facts: %s: %s\n", d.c_str(), e.what());
      return 2;
    }
  }
  std::cout << j.dump(1) << "\n";
  return 0;
}

int runReport(const std::vector<std::string>& dirs, const std::string& out) {
  const char* env_python = std::getenv("GREENMPS_PYTHON");
  const std::string python = env_python ? env_python : "/usr/bin/python3";
  const fs::path package = fs::path(kSourceDir) / "tools" / "report";
  std::error_code ec;
  if (!fs::exists(package / "__main__.py", ec)) {
    std::fprintf(stderr, "greenmps: the report %s is missing\n", package.string().c_str());
    return 1;
  }
  std::string cmd = shellQuote(python) + " -B " + shellQuote(package.string());
  for (const auto& d : dirs) cmd += " " + shellQuote(d);
  if (!out.empty()) cmd += " --out " + shellQuote(out);
  cmd += " --greenmps " + shellQuote(greenmpsExecutable(""));
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    const bool no_python = WIFEXITED(rc) && WEXITSTATUS(rc) == 127;  // the shell's "not found"
    std::fprintf(stderr, "greenmps: the report failed (%s): %s\n", cmd.c_str(),
                 no_python ? "it needs Debian's python3 and python3-matplotlib "
                             "(scripts/install-deps.sh)"
                           : "its message is above");
    return WIFEXITED(rc) && WEXITSTATUS(rc) != 0 ? WEXITSTATUS(rc) : 1;
  }
  return 0;
}

}  // namespace greenmps
