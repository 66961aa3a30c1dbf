// The case loader's cross-checks (case_checks.hpp).
#include "case_checks.hpp"

#include <algorithm>
#include <cstdio>
#include <string>
#include <utility>

namespace greenmps {

using toml_reader::inQuotes;
using toml_reader::TableReader;

namespace {

constexpr double kGeometryTolerance = 1e-12;  // [m], for "inside the tank/domain"

bool contains(const Bounds& outer, const Bounds& inner) {
  for (int d = 0; d < 2; ++d) {
    if (inner.min[d] < outer.min[d] - kGeometryTolerance) return false;
    if (inner.max[d] > outer.max[d] + kGeometryTolerance) return false;
  }
  return true;
}

/// "(x 0.00..0.60 vs 0.00..0.50)" for the first axis on which `inner` leaves `outer`, with
/// as many decimals as it takes to show the difference.
std::string describeExcess(const Bounds& inner, const Bounds& outer) {
  int d = 0;
  if (inner.min[0] >= outer.min[0] - kGeometryTolerance &&
      inner.max[0] <= outer.max[0] + kGeometryTolerance) {
    d = 1;
  }
  auto fixed = [](double v, int decimals) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return std::string(buf);
  };
  int decimals = 2;
  while (decimals < 12 && fixed(inner.min[d], decimals) == fixed(outer.min[d], decimals) &&
         fixed(inner.max[d], decimals) == fixed(outer.max[d], decimals)) {
    ++decimals;
  }
  return std::string("(") + (d == 0 ? "x " : "y ") + fixed(inner.min[d], decimals) + ".." +
         fixed(inner.max[d], decimals) + " vs " + fixed(outer.min[d], decimals) + ".." +
         fixed(outer.max[d], decimals) + ")";
}

}  // namespace

Bounds boundsOf(const Shape& s) {
  if (s.kind != "polygon") return {s.min, s.max};
  Bounds b{s.points.front(), s.points.front()};
  for (const auto& p : s.points) {
    for (int d = 0; d < 2; ++d) {
      b.min[d] = std::min(b.min[d], p[d]);
      b.max[d] = std::max(b.max[d], p[d]);
    }
  }
  return b;
}

void checkGeometry(const CaseConfig& c, const std::vector<TableReader>& fluid_tables,
                   const std::vector<TableReader>& probe_tables) {
  std::vector<std::pair<const Body*, Bounds>> tanks;
  for (const Body& b : c.bodies) {
    for (const Shape& s : b.shapes) {
      if (s.kind == "tank") tanks.emplace_back(&b, Bounds{s.min, s.max});
    }
  }
  for (std::size_t i = 0; i < c.fluids.size(); ++i) {
    const FluidRegion& f = c.fluids[i];
    const TableReader& r = fluid_tables[i];
    const std::string_view shape_key = f.shape.kind;
    const Bounds fb = boundsOf(f.shape);
    if (c.domain.has_bounds) {
      const Bounds domain{c.domain.min, c.domain.max};
      if (!contains(domain, fb)) {
        r.fail(shape_key, "fluid " + inQuotes(f.name) + " extends outside the domain " +
                              describeExcess(fb, domain));
      }
    }
    if (tanks.empty()) continue;
    // Report against the tank that overlaps the fluid most.
    const std::pair<const Body*, Bounds>* nearest = &tanks.front();
    double best_overlap = -1.0;
    bool inside = false;
    for (const auto& tank : tanks) {
      if (contains(tank.second, fb)) inside = true;
      double overlap = 1.0;
      for (int d = 0; d < 2; ++d) {
        overlap *= std::max(
            0.0, std::min(fb.max[d], tank.second.max[d]) - std::max(fb.min[d], tank.second.min[d]));
      }
      if (overlap > best_overlap) {
        best_overlap = overlap;
        nearest = &tank;
      }
    }
    if (!inside) {
      r.fail(shape_key, "fluid " + inQuotes(f.name) + " extends outside the tank " +
                            inQuotes(nearest->first->name) + " " +
                            describeExcess(fb, nearest->second));
    }
  }
  for (std::size_t i = 0; i < c.probes.size(); ++i) {
    const ProbeConfig& p = c.probes[i];
    if (p.type != "force") continue;
    if (c.bodyIndex(p.body) >= 0) continue;
    std::string names;
    for (const Body& b : c.bodies) names += (names.empty() ? "" : ", ") + inQuotes(b.name);
    probe_tables[i].fail(
        "body", "probe " + inQuotes(p.name) + ": there is no [[body]] named " + inQuotes(p.body) +
                    (names.empty() ? " (no bodies are defined)" : " (bodies: " + names + ")"));
  }
}

void checkGeneratedInDomain(const CaseConfig& c, const GreenWaterParts& expanded,
                            const TableReader& top) {
  if (!c.domain.has_bounds) return;
  const Bounds domain{c.domain.min, c.domain.max};
  for (const FluidRegion& f : expanded.fluids) {
    const Bounds fb = boundsOf(f.shape);
    if (!contains(domain, fb)) {
      top.fail("green_water", "the green-water fluid " + inQuotes(f.name) +
                                  " extends outside the domain " + describeExcess(fb, domain) +
                                  ": widen [domain] min/max or remove [domain]");
    }
  }
}

}  // namespace greenmps
