// The green-water case type (SPEC §3, §7): a [green_water] table that the case loader expands
// into ordinary fluids, bodies and probes, so that geometry and solver need no special case.
// Keys, defaults, assumptions and the resolution rules are in docs/case-format.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "case_config.hpp"
#include "toml_reader.hpp"

namespace greenmps {

struct GreenWaterProtection {
  std::string type = "none";    // "none" | "solid" | "grating"
  std::string orientation;      // "vertical" | "horizontal" (required unless type = none)
  double length = 0.0;          // lb [m]
  double thickness = 0.006;     // tb [m]
  double slat_angle = 45.0;     // [deg], counter-clockwise from the plate's axis
  double slat_pitch = 0.0;      // normal distance between slat centre lines [m] (default tb)
  double slat_thickness = 0.0;  // [m] (default tb/3)
  std::string file;             // where [green_water.protection] is, for the refusal
  int line = 0;
};

struct GreenWaterConfig {
  double h0 = 0.0;  // reservoir column [m], required
  double h1 = 0.120;
  double tank_length = 1.0;
  double tank_height = 0.45;
  double reservoir_length = 0.30;
  double structure_x = 0.80;  // bow
  double deck_height = 0.150;
  double b0 = 0.18;
  double a0_height = 0.15;
  double a0_thickness = 0.02;
  double wp0_x = 0.70;
  double c0_height = 0.01;
  double resolution = 0.0;  // h1 / l0; 0 = not given (particles.spacing then required)
  GreenWaterProtection protection;
  int line = 0;  // line of [green_water]
};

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
