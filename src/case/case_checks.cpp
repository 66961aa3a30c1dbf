// The case loader's cross-checks (case_checks.hpp).
#include "case/case_checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "case/packing.hpp"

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

std::string format(const char* spec, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, spec, v);
  return buf;
}

/// Whether a body's shape reaches into the fluid box `fb`: a box or a polygon's bounds
/// overlapping it (touching is fine: the fluid's rows keep a/2 and h/2 from its sides), a
/// tank's walls (wall_layers l0 thick) unless the box lies inside the tank's interior.
bool reachesInto(const Shape& s, const Bounds& fb, double wall_thickness) {
  auto overlaps = [&fb](const Bounds& b) {
    for (int d = 0; d < 2; ++d)
      if (!(fb.min[d] < b.max[d] - kGeometryTolerance && b.min[d] < fb.max[d] - kGeometryTolerance))
        return false;
    return true;
  };
  if (s.kind != "tank") return overlaps(boundsOf(s));
  if (contains(Bounds{s.min, s.max}, fb)) return false;
  return overlaps(Bounds{{s.min[0] - wall_thickness, s.min[1] - wall_thickness},
                         {s.max[0] + wall_thickness, s.max[1]}});
}

/// Closed intervals meeting in both axes: boxes that overlap or touch.
bool meets(const Bounds& u, const Bounds& v) {
  for (int d = 0; d < 2; ++d)
    if (u.max[d] < v.min[d] - kGeometryTolerance || v.max[d] < u.min[d] - kGeometryTolerance)
      return false;
  return true;
}

/// A width (or height) near `size` whose fit (fitHexagonalRows, rounding by `regular`) gives
/// exactly the spacing `spacing` and that is a multiple of l0 (the sides on lattice lines):
/// n spacing for the n nearest size / spacing that does; 0 when none within three of it does.
double fittingSize(double size, double spacing, double regular, double l0) {
  const long n0 = std::lround(size / spacing);
  for (long dn = 0; dn <= 3; ++dn)
    for (const long n : {n0 - dn, n0 + dn}) {
      const double v = static_cast<double>(n) * spacing;
      if (n >= 1 && std::lround(v / regular) == n &&
          std::abs(v - std::round(v / l0) * l0) <= 1e-6 * l0)
        return v;
    }
  return 0.0;
}

/// particles.packing = "hexagonal": every fluid a box with its sides on lattice lines (multiples
/// of l0, where the bodies' faces are built), that no body or other fluid box reaches into or
/// touches, whose fitted rows (fitHexagonalRows) are within 10 % of the regular hexagon's
/// spacings and are those of the first fluid, since pnd0 and λ0 are summed over one row lattice.
void checkHexagonalFluids(const CaseConfig& c, const std::vector<TableReader>& fluid_tables) {
  const double l0 = c.particles.spacing;
  const double regular_a = kHexagonalSpacing * l0;
  const double regular_h = kHexagonalRowSpacing * l0;
  const std::string other = ", or use particles.packing = \"square\"";
  HexagonalRows first;
  for (std::size_t i = 0; i < c.fluids.size(); ++i) {
    const FluidRegion& f = c.fluids[i];
    const TableReader& r = fluid_tables[i];
    const std::string name = "fluid " + inQuotes(f.name);
    if (f.shape.kind != "box") {
      r.fail(f.shape.kind, name + " is a " + f.shape.kind +
                               ": particles.packing = \"hexagonal\" fills boxes only; give it "
                               "as a box" +
                               other);
    }
    for (int d = 0; d < 2; ++d)
      for (const double side : {f.shape.min[d], f.shape.max[d]}) {
        const double nearest = std::round(side / l0) * l0;
        if (std::abs(side - nearest) > 1e-6 * l0) {
          r.fail("box", name + ": its side " + (d == 0 ? "x" : "y") + " = " + format("%.9g", side) +
                            " m is not on a multiple of l0 = " + format("%g", l0) +
                            " m, where bodies' faces are built; the hexagonal rows keep a/2 and "
                            "h/2 from the walls only when the box's sides are there: move it to " +
                            format("%.9g", nearest) + " m" + other);
        }
      }
    const HexagonalRows rows = fitHexagonalRows(f.shape, l0);
    auto near = [](double u, double v) { return std::abs(u / v - 1.0) <= 0.1; };
    if (!(near(rows.a, regular_a) && near(rows.h, regular_h) &&
          near(rows.h / rows.a, kHexagonalRowSpacing / kHexagonalSpacing))) {
      r.fail("box", name + " fits hexagonal rows a = " + format("%.4g", rows.a / l0) +
                        " l0 apart and h = " + format("%.4g", rows.h / l0) +
                        " l0, more than 10 % from the regular hexagon's (a = 1.0746 l0, h = "
                        "0.9306 l0, h/a = 0.866): make it larger" +
                        other);
    }
    for (std::size_t b = 0; b < c.bodies.size(); ++b)
      for (const Shape& s : c.bodies[b].shapes)
        if (reachesInto(s, boundsOf(f.shape), c.particles.wall_layers * l0)) {
          r.fail("box", "body " + inQuotes(c.bodies[b].name) + " (line " + std::to_string(s.line) +
                            ") reaches into " + name +
                            ": particles.packing = \"hexagonal\" fills boxes that no body "
                            "reaches into; move the body out of the box or split the box" +
                            other);
        }
    for (std::size_t j = 0; j < i; ++j)
      if (meets(boundsOf(c.fluids[j].shape), boundsOf(f.shape))) {
        r.fail("box", name + " meets fluid " + inQuotes(c.fluids[j].name) + " (line " +
                          std::to_string(c.fluids[j].line) +
                          "): the hexagonal rows fill each box on its own, and the rows of boxes "
                          "that meet or overlap do not join into one lattice; make them one box "
                          "or keep them apart" +
                          other);
      }
    if (i == 0) {
      first = rows;
      continue;
    }
    // To 1e-6: pnd0 and λ0 then differ by about as much, far below what the fill changes.
    auto same = [](double u, double v) { return std::abs(u - v) <= 1e-6 * v; };
    if (!same(rows.a, first.a) || !same(rows.h, first.h)) {
      const double w = fittingSize(f.shape.max[0] - f.shape.min[0], first.a, regular_a, l0);
      const double ht = fittingSize(f.shape.max[1] - f.shape.min[1], first.h, regular_h, l0);
      r.fail(
          "box",
          name + " gets hexagonal rows a = " + format("%.6g", rows.a) +
              " m apart and h = " + format("%.6g", rows.h) + " m, fluid " +
              inQuotes(c.fluids[0].name) + " (line " + std::to_string(c.fluids[0].line) +
              ") a = " + format("%.6g", first.a) + " m and h = " + format("%.6g", first.h) +
              " m: pnd0 and lambda0 are summed over one row lattice per case; " +
              (w > 0.0 && ht > 0.0
                   ? "make its width a multiple of a and its height of h (" + format("%.9g", w) +
                         " m by " + format("%.9g", ht) + " m would do)"
                   : "no box near its size with its sides on multiples of l0 fits those "
                     "rows; give it the first fluid's size (" +
                         format("%.9g", first.a * static_cast<double>(first.columns)) + " m by " +
                         format("%.9g", first.h * static_cast<double>(first.rows)) + " m)") +
              other);
    }
  }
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
  if (c.particles.packing == "hexagonal") checkHexagonalFluids(c, fluid_tables);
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
