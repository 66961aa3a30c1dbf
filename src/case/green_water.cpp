// [green_water]: the wet dam break on a fixed deck (SPEC §3), expanded into plain case parts.
#include "case/green_water.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "case/case_error.hpp"

namespace greenmps {

namespace {

using toml_reader::greaterThan;
using toml_reader::in;
using toml_reader::Range;
using toml_reader::TableReader;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRelTol = 1e-9;    // for "spacing equals h1 / resolution" and the l0 rules
constexpr double kDeckBand = 0.01;  // deck_b0 region: deck_height ± this [m]

Range named(Range r, std::string lo_name, std::string hi_name) {
  r.lo_name = std::move(lo_name);
  r.hi_name = std::move(hi_name);
  return r;
}

/// "4.0", "3.75", "1.88": millimetres with three significant digits, at least one decimal.
std::string mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", metres * 1000.0);
  std::string s(buf);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string oneDecimal(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

Shape box(double x0, double y0, double x1, double y1) {
  Shape s;
  s.kind = "box";
  s.min = {x0, y0};
  s.max = {x1, y1};
  return s;
}

double polygonArea(const std::vector<Point2>& pts) {
  double twice = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Point2& p = pts[i];
    const Point2& q = pts[(i + 1) % pts.size()];
    twice += p[0] * q[1] - q[0] * p[1];
  }
  return 0.5 * twice;
}

/// Sutherland–Hodgman: the part of the convex polygon `poly` with sign * p[axis] <= sign * bound.
std::vector<Point2> clipHalfPlane(const std::vector<Point2>& poly, int axis, double bound,
                                  double sign) {
  std::vector<Point2> out;
  auto inside = [&](const Point2& p) { return sign * p[axis] <= sign * bound; };
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point2& a = poly[i];
    const Point2& b = poly[(i + 1) % poly.size()];
    const bool ia = inside(a), ib = inside(b);
    if (ia) out.push_back(a);
    if (ia != ib) {
      const double t = (bound - a[axis]) / (b[axis] - a[axis]);
      out.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])});
    }
  }
  return out;
}

/// The slats of a grating filling the envelope [lo, hi]: parallel rectangles of thickness t,
/// centre lines `pitch` apart (normal distance), inclined at `angle_deg` counter-clockwise
/// from the plate axis `axis`, one centred on the envelope centre, clipped to the envelope.
/// Clipped corner pieces smaller than t²/4 are dropped (they would hold no lattice node).
std::vector<Shape> slats(const Point2& lo, const Point2& hi, const Point2& axis, double angle_deg,
                         double pitch, double t) {
  const double a = angle_deg * kPi / 180.0;
  const Point2 d{axis[0] * std::cos(a) - axis[1] * std::sin(a),
                 axis[0] * std::sin(a) + axis[1] * std::cos(a)};
  const Point2 n{-d[1], d[0]};
  const Point2 c{0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])};
  const double half_diag = 0.5 * std::hypot(hi[0] - lo[0], hi[1] - lo[1]);
  const double reach = half_diag + t;  // every slat touching the envelope is within this
  const int k_max = static_cast<int>(std::ceil(reach / pitch));
  std::vector<Shape> out;
  for (int k = -k_max; k <= k_max; ++k) {
    const Point2 q{c[0] + k * pitch * n[0], c[1] + k * pitch * n[1]};
    const double L = 2.0 * half_diag + t;
    std::vector<Point2> poly;
    for (const auto& [sl, sn] : {std::pair{-1.0, -0.5}, {1.0, -0.5}, {1.0, 0.5}, {-1.0, 0.5}}) {
      poly.push_back({q[0] + sl * L * d[0] + sn * t * n[0], q[1] + sl * L * d[1] + sn * t * n[1]});
    }
    poly = clipHalfPlane(poly, 0, lo[0], -1.0);
    poly = clipHalfPlane(poly, 0, hi[0], 1.0);
    poly = clipHalfPlane(poly, 1, lo[1], -1.0);
    poly = clipHalfPlane(poly, 1, hi[1], 1.0);
    if (poly.size() < 3 || std::abs(polygonArea(poly)) < 0.25 * t * t) continue;
    if (polygonArea(poly) < 0.0) std::reverse(poly.begin(), poly.end());
    Shape s;
    s.kind = "polygon";
    s.points = std::move(poly);
    out.push_back(std::move(s));
  }
  return out;
}

/// A minimum of `needed` l0 for a length `what`; throws the refusal when l0 breaks it.
/// `spacing_max` is the largest l0 all of the protection's rules accept.
void require(const GreenWaterConfig& g, double l0, const std::string& what, double length,
             double needed, double spacing_max) {
  if (length >= needed * l0 * (1.0 - kRelTol)) return;
  const double resolution = std::ceil(g.h1 / spacing_max * (1.0 - kRelTol));
  char needed_text[16];
  std::snprintf(needed_text, sizeof needed_text, "%.3g", needed);
  // A length far below any spacing (found by the fuzzer: a thickness of 6e-40 m) needs a
  // resolution no integer type holds: it is written as a number, not converted.
  char resolution_text[64];
  if (resolution < 1e9)
    std::snprintf(resolution_text, sizeof resolution_text, "%ld", static_cast<long>(resolution));
  else
    std::snprintf(resolution_text, sizeof resolution_text, "%.3g, more than any run can have",
                  resolution);
  throw CaseError(g.protection.file, g.protection.line,
                  what + " " + mm(length) + " mm is " + oneDecimal(length / l0) +
                      " l0 at l0 = " + mm(l0) + " mm; at least " + needed_text +
                      " l0 is needed (spacing <= " + mm(spacing_max) +
                      " mm, i.e. resolution >= " + resolution_text + ")");
}

void checkResolvable(const GreenWaterConfig& g, double l0) {
  const GreenWaterProtection& p = g.protection;
  if (p.type == "solid") {
    require(g, l0, "solid protection thickness", p.thickness, 1.0, p.thickness);
  } else if (p.type == "grating") {
    // A band of normal width t holds a 4-connected (watertight, wall on both faces) row of
    // lattice nodes only if t >= l0 (|d_x| + |d_y|), d the slat direction: sqrt(2) l0 at 45°.
    // Thinner, it may hold a single diagonal chain whose face areas cancel and that fluid
    // particles pass through.
    const double a = (p.orientation == "vertical" ? 90.0 : 180.0) + p.slat_angle;
    const double rows = std::abs(std::cos(a * kPi / 180.0)) + std::abs(std::sin(a * kPi / 180.0));
    const double gap = p.slat_pitch - p.slat_thickness;
    const double spacing_max = std::min(gap / 2.0, p.slat_thickness / rows);
    require(g, l0, "grating slat gap", gap, 2.0, spacing_max);
    require(g, l0, "grating slat thickness", p.slat_thickness, rows, spacing_max);
  }
}

void readProtection(const TableReader& gw, GreenWaterConfig& g) {
  const TableReader r = gw.subTable("protection");
  GreenWaterProtection& p = g.protection;
  p.file = r.origins().fileOf(r.table() ? r.table() : gw.table());
  p.line = r.table() ? r.line() : gw.line();
  p.type = r.choice("type", p.type, {"none", "solid", "grating"});
  static const std::vector<std::pair<std::string_view, std::vector<std::string_view>>> by_type = {
      {"none", {"type"}},
      {"solid", {"type", "orientation", "length", "thickness", "level"}},
      {"grating",
       {"type", "orientation", "length", "thickness", "level", "slat_angle", "slat_pitch",
        "slat_thickness"}}};
  std::vector<std::string_view> known;
  for (const auto& [type, keys] : by_type)
    if (type == p.type) known = keys;
  r.expectKeys(known, [&](std::string_view key) {
    std::string users;
    for (const auto& [type, keys] : by_type)
      if (type != "none" && std::find(keys.begin(), keys.end(), key) != keys.end())
        users += (users.empty() ? "\"" : ", \"") + std::string(type) + "\"";
    return users.empty() ? users : "used by type " + users + ", not \"" + p.type + "\"";
  });
  if (p.type == "none") return;
  r.required("orientation");
  p.orientation = r.choice("orientation", "", {"vertical", "horizontal"});
  p.thickness = r.number("thickness", p.thickness, greaterThan(0.0));
  const bool vertical = p.orientation == "vertical";
  if (vertical && r.has("level")) {
    r.fail("level",
           "green_water.protection.level places a horizontal protection (below or above the "
           "deck level); a vertical one stands on the deck: remove the key");
  }
  p.level = r.choice("level", p.level, {"below", "above"});
  const double room = vertical ? g.tank_height - g.deck_height : g.structure_x;
  p.length = r.requiredNumber("length",
                              named(in(0.0, room, "(]"), "",
                                    vertical ? "green_water.tank_height - green_water.deck_height"
                                             : "green_water.structure_x"));
  const bool above = !vertical && p.level == "above";
  const double thick_room = vertical ? g.tank_length - g.a0_thickness - g.structure_x
                            : above  ? g.tank_height - g.deck_height
                                     : g.deck_height;
  if (p.thickness >= thick_room) {
    r.fail("thickness",
           "green_water.protection.thickness = " + toml_reader::formatNumber(p.thickness) +
               " must be < " + toml_reader::formatNumber(thick_room) +
               (vertical ? " (the deck between the bow and a0)"
                : above  ? " (green_water.tank_height - green_water.deck_height)"
                         : " (green_water.deck_height)"));
  }
  if (p.type != "grating") return;
  p.slat_angle = r.number("slat_angle", vertical ? kSlatAngleVertical : kSlatAngleHorizontal,
                          in(0.0, 180.0, "()"));
  p.slat_pitch =
      r.number("slat_pitch", p.thickness, in(GreenWaterProtection::kMinSlatPitch, 1.0, "[]"));
  Range t_range = in(0.0, p.slat_pitch, "()");
  t_range.hi_name = "green_water.protection.slat_pitch";
  p.slat_thickness = r.number("slat_thickness", p.thickness / 3.0, t_range);
}

}  // namespace

std::optional<GreenWaterConfig> readGreenWater(const TableReader& top) {
  if (!top.has("green_water")) return std::nullopt;
  const TableReader r = top.subTable("green_water");
  r.expectKeys({"h0", "h1", "tank_length", "tank_height", "reservoir_length", "structure_x",
                "deck_height", "b0", "a0_height", "a0_thickness", "wp0_x", "c0_height",
                "resolution", "protection"});
  GreenWaterConfig g;
  g.line = r.line();
  g.tank_length =
      r.number("tank_length", g.tank_length, in(0.0, toml_reader::kMaxCoordinate, "(]"));
  g.tank_height =
      r.number("tank_height", g.tank_height, in(0.0, toml_reader::kMaxCoordinate, "(]"));
  const std::string L = "green_water.tank_length", H = "green_water.tank_height";
  g.h0 = r.requiredNumber("h0", named(in(0.0, g.tank_height, "(]"), "", H));
  g.h1 = r.number("h1", g.h1, named(in(0.0, g.tank_height, "(]"), "", H));
  g.structure_x =
      r.number("structure_x", g.structure_x, named(in(0.0, g.tank_length, "()"), "", L));
  g.reservoir_length = r.number("reservoir_length", g.reservoir_length,
                                named(in(0.0, g.structure_x, "()"), "", "green_water.structure_x"));
  g.deck_height =
      r.number("deck_height", g.deck_height, named(in(0.0, g.tank_height, "()"), "", H));
  const double deck_length = g.tank_length - g.structure_x;
  const std::string deck = "green_water.tank_length - green_water.structure_x";
  g.a0_thickness =
      r.number("a0_thickness", g.a0_thickness, named(in(0.0, deck_length, "()"), "", deck));
  g.b0 = r.number("b0", g.b0, named(in(0.0, deck_length, "(]"), "", deck));
  g.a0_height = r.number("a0_height", g.a0_height,
                         named(in(0.0, g.tank_height - g.deck_height, "(]"), "",
                               "green_water.tank_height - green_water.deck_height"));
  g.wp0_x = r.number("wp0_x", g.wp0_x, named(in(0.0, g.tank_length, "()"), "", L));
  g.c0_height = r.number("c0_height", g.c0_height,
                         named(in(0.0, g.a0_height, "[]"), "", "green_water.a0_height"));
  g.resolution = r.number("resolution", 0.0, in(0.0, GreenWaterConfig::kMaxResolution, "(]"));
  readProtection(r, g);
  // The hexagonal rows fill fluid boxes that no body reaches into and that meet no other box:
  // the green-water tank's fluids meet the structure and each other.
  if (top.has("particles")) {
    const TableReader particles = top.subTable("particles");
    if (particles.has("packing") && particles.string("packing", "square") == "hexagonal") {
      particles.fail("packing",
                     "particles.packing = \"hexagonal\" is for still water in a box; a "
                     "[green_water] case's fluids meet the structure and each other, and it is "
                     "built on the square lattice: use \"square\"");
    }
  }

  if (g.resolution > 0.0) {
    // The implied spacing obeys particles.spacing's own range, so that the case as run, which
    // writes the spacing, reads back (found by scripts/fuzz.sh: resolution = 5e-5).
    const double implied = greenWaterSpacing(g);
    if (!(implied <= ParticlesConfig::kMaxSpacing)) {
      r.fail("resolution", "green_water.resolution = " + toml_reader::formatNumber(g.resolution) +
                               " gives particles.spacing = h1 / resolution = " +
                               toml_reader::formatNumber(implied) +
                               " m, which must be <= 1 m: give resolution >= h1 / 1 m = " +
                               toml_reader::formatNumber(g.h1 / ParticlesConfig::kMaxSpacing));
    }
    const TableReader particles = top.subTable("particles");
    if (particles.has("spacing")) {
      const double s =
          toml_reader::toNumber(*particles.get("spacing"), "particles.spacing", top.origins());
      if (!(std::abs(s - implied) <= kRelTol * implied)) {
        particles.fail("spacing", "particles.spacing = " + toml_reader::formatNumber(s) +
                                      " contradicts green_water.resolution = " +
                                      toml_reader::formatNumber(g.resolution) +
                                      " (h1 / resolution = " + toml_reader::formatNumber(implied) +
                                      " m): give only one of them");
      }
    }
  }
  return g;
}

double greenWaterSpacing(const GreenWaterConfig& g) {
  return g.resolution > 0.0 ? g.h1 / g.resolution : 0.0;
}

GreenWaterParts expandGreenWater(const GreenWaterConfig& g, double l0) {
  checkResolvable(g, l0);
  GreenWaterParts parts;
  auto fluid = [&](const char* name, Shape s) {
    FluidRegion f;
    f.name = name;
    f.shape = std::move(s);
    f.shape.line = g.line;
    f.line = g.line;
    parts.fluids.push_back(std::move(f));
  };
  fluid("reservoir", box(0.0, 0.0, g.reservoir_length, g.h0));
  fluid("downstream", box(g.reservoir_length, 0.0, g.structure_x, g.h1));

  auto body = [&](const char* name, std::vector<Shape> shapes) {
    Body b;
    b.name = name;
    b.line = g.line;
    for (auto& s : shapes) s.line = g.line;
    b.shapes = std::move(shapes);
    parts.bodies.push_back(std::move(b));
  };
  Shape tank;
  tank.kind = "tank";
  tank.min = {0.0, 0.0};
  tank.max = {g.tank_length, g.tank_height};
  body("tank", {tank});
  body("structure", {box(g.structure_x, 0.0, g.tank_length, g.deck_height)});
  const double a0_x = g.tank_length - g.a0_thickness;
  body("a0", {box(a0_x, g.deck_height, g.tank_length, g.deck_height + g.a0_height)});

  const GreenWaterProtection& p = g.protection;
  const bool protected_bow = p.type != "none";
  if (protected_bow) {
    const bool vertical = p.orientation == "vertical";
    // A horizontal protection lies below the deck level (its top face flush with the deck,
    // the default) or above it (its bottom face at deck level: a lip one thickness high).
    const double bottom = p.level == "above" ? g.deck_height : g.deck_height - p.thickness;
    const Point2 lo =
        vertical ? Point2{g.structure_x, g.deck_height} : Point2{g.structure_x - p.length, bottom};
    const Point2 hi = vertical ? Point2{g.structure_x + p.thickness, g.deck_height + p.length}
                               : Point2{g.structure_x, bottom + p.thickness};
    if (p.type == "solid") {
      body("protection", {box(lo[0], lo[1], hi[0], hi[1])});
    } else {
      const Point2 axis = vertical ? Point2{0.0, 1.0} : Point2{-1.0, 0.0};
      body("protection", slats(lo, hi, axis, p.slat_angle, p.slat_pitch, p.slat_thickness));
    }
  }

  auto probe = [&](const char* name, const char* type) -> ProbeConfig& {
    ProbeConfig q;
    q.name = name;
    q.type = type;
    q.line = g.line;
    parts.probes.push_back(std::move(q));
    return parts.probes.back();
  };
  probe("wall_a0", "force").body = "a0";
  if (protected_bow) probe("protection", "force").body = "protection";
  ProbeConfig& deck = probe("deck_b0", "force");
  deck.body = "structure";
  deck.has_region = true;
  deck.region_min = {g.structure_x, g.deck_height - kDeckBand};
  deck.region_max = {g.structure_x + g.b0, g.deck_height + kDeckBand};
  ProbeConfig& c0 = probe("pressure_c0", "pressure");
  c0.point = {a0_x, g.deck_height + g.c0_height};
  c0.from = "wall";
  probe("wave_wp0", "elevation").x = g.wp0_x;
  ProbeConfig& r0 = probe("volume_r0", "volume");
  r0.has_region = true;
  r0.region_min = {g.structure_x, g.deck_height};
  r0.region_max = {a0_x, g.tank_height};
  return parts;
}

}  // namespace greenmps
