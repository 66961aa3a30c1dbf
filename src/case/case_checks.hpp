// The case loader's cross-checks: what holds only between the elements of a case (a fluid
// inside the domain and a tank, a force probe on a body that exists), each refused at the
// line of the element that breaks it (case_loader.cpp reads the elements one by one).
#pragma once

#include <vector>

#include "case/case_config.hpp"
#include "case/green_water.hpp"
#include "case/toml_reader.hpp"

namespace greenmps {

/// The bounding box of a shape.
struct Bounds {
  Point2 min;
  Point2 max;
};

Bounds boundsOf(const Shape& s);

/// Fluid inside the domain and, when there are tanks, inside one tank interior; force probes
/// on existing bodies. `fluid_tables` and `probe_tables` (in the order of c.fluids and
/// c.probes) carry where to report.
void checkGeometry(const CaseConfig& c, const std::vector<toml_reader::TableReader>& fluid_tables,
                   const std::vector<toml_reader::TableReader>& probe_tables);

/// The fluids [green_water] generated inside [domain], reported at `top`'s [green_water].
void checkGeneratedInDomain(const CaseConfig& c, const GreenWaterParts& expanded,
                            const toml_reader::TableReader& top);

}  // namespace greenmps
