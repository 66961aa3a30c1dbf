// The green-water case type (SPEC §3, §7): a [green_water] table that the case loader expands
// into ordinary fluids, bodies and probes, so that geometry and solver need no special case.
// Keys, defaults, assumptions and the resolution rules are in docs/case-format.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "case/case_config.hpp"
#include "case/toml_reader.hpp"

namespace greenmps {

// GreenWaterProtection and GreenWaterConfig: case_config.hpp (CaseConfig records them).

/// The ordinary case parts a [green_water] table stands for, in this order:
/// fluids "reservoir", "downstream"; bodies "tank", "structure", "a0" [, "protection"];
/// probes "wall_a0" [, "protection"], "deck_b0", "pressure_c0", "wave_wp0", "volume_r0".
struct GreenWaterParts {
  std::vector<FluidRegion> fluids;
  std::vector<Body> bodies;
  std::vector<ProbeConfig> probes;
};

/// Reads and validates [green_water] of the document `top` (nullopt when there is none).
/// Fails (CaseError) at particles.spacing when it contradicts green_water.resolution.
std::optional<GreenWaterConfig> readGreenWater(const toml_reader::TableReader& top);

/// particles.spacing implied by green_water.resolution: h1 / resolution, 0 when not given.
double greenWaterSpacing(const GreenWaterConfig& g);

/// The fluids, bodies and probes at spacing l0. Throws CaseError at [green_water.protection]
/// when l0 cannot represent the protection (docs/case-format.md: slat gap >= 2 l0, slat and
/// plate thickness >= 1 l0).
GreenWaterParts expandGreenWater(const GreenWaterConfig& g, double l0);

}  // namespace greenmps
