// Case files: TOML text (plus --set overrides) to a validated CaseConfig, and back.
// The schema and every key's meaning, unit, default and range are in docs/case-format.md.
#include "case/case_loader.hpp"
#include "case/case_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>

#include "case/case_checks.hpp"
#include "case/green_water.hpp"
#include "case/overrides.hpp"
#include "case/toml_reader.hpp"

namespace greenmps {

namespace {

using toml_reader::formatPoint;
using toml_reader::in;
using toml_reader::inQuotes;
using toml_reader::Origins;
using toml_reader::Range;
using toml_reader::TableReader;

constexpr std::uintmax_t kMaxCaseBytes = std::uintmax_t{16} << 20;

/// Names that become file or folder names: [A-Za-z0-9_.-]+.
bool isFileName(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '.' || c == '-';
  });
}

std::string readName(const TableReader& r, bool file_name) {
  std::string name = r.requiredString("name");
  if (name.empty()) r.fail("name", r.path("name") + " must not be empty");
  if (file_name && !isFileName(name)) {
    r.fail("name", r.path("name") + " = " + inQuotes(name) +
                       " may hold only letters, digits and _ . - (it becomes a file name)");
  }
  return name;
}

// ---- geometry -----------------------------------------------------------------------------

/// A rectangle {min = [x, y], max = [x, y]} with max > min: a box or a tank interior.
Shape readRectangle(const TableReader& parent, std::string_view key) {
  const TableReader r = parent.subTable(key);
  r.expectKeys({"min", "max"});
  Shape s;
  s.kind = std::string(key);
  s.min = r.requiredPoint("min");
  s.max = r.requiredPoint("max");
  s.line = r.line();
  if (!(s.max[0] > s.min[0] && s.max[1] > s.min[1])) {
    r.failHere(parent.path(key) + ": max " + formatPoint(s.max) + " must be > min " +
               formatPoint(s.min) + " in both x and y");
  }
  return s;
}

Shape readPolygon(const TableReader& parent) {
  const toml::node& node = parent.required("polygon");
  const std::string path = parent.path("polygon");
  const Origins& origins = parent.origins();
  const auto* a = node.as_array();
  if (!a)
    origins.fail(&node,
                 path + " must be an array of [x, y] points, got " + toml_reader::typeName(node));
  Shape s;
  s.kind = "polygon";
  s.line = origins.lineOf(&node);
  for (std::size_t i = 0; i < a->size(); ++i) {
    s.points.push_back(
        toml_reader::toPoint(*a->get(i), path + "[" + std::to_string(i) + "]", origins));
  }
  if (s.points.size() < 3) {
    origins.fail(&node,
                 path + " must have at least 3 points, got " + std::to_string(s.points.size()));
  }
  // Shoelace area, against the bounding box so that the test is scale-free.
  double twice_area = 0.0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const Point2& p = s.points[i];
    const Point2& q = s.points[(i + 1) % s.points.size()];
    twice_area += p[0] * q[1] - q[0] * p[1];
  }
  const Bounds b = boundsOf(s);
  const double box_area = (b.max[0] - b.min[0]) * (b.max[1] - b.min[1]);
  if (!(std::abs(twice_area) > 1e-12 * box_area) || box_area == 0.0) {
    origins.fail(&node, path + " has zero area");
  }
  return s;
}

Shape readShape(const TableReader& parent, std::string_view kind) {
  return kind == "polygon" ? readPolygon(parent) : readRectangle(parent, kind);
}

/// The shape keys among `kinds` present in `r`, in document order.
std::vector<std::string_view> presentShapeKeys(const TableReader& r,
                                               const std::vector<std::string_view>& kinds) {
  std::vector<std::string_view> present;
  for (const auto k : kinds) {
    if (r.has(k)) present.push_back(k);
  }
  auto position = [&](std::string_view k) {
    const auto& src = r.get(k)->source().begin;
    return std::make_pair(src.line, src.column);
  };
  std::stable_sort(present.begin(), present.end(),
                   [&](auto a, auto b) { return position(a) < position(b); });
  return present;
}

// ---- sections -----------------------------------------------------------------------------

void readCaseTable(const TableReader& top, CaseConfig& c) {
  const TableReader r = top.subTable("case");
  r.expectKeys({"name", "description"});
  c.name = readName(r, true);
  c.description = r.string("description", "");
}

void readParticles(const TableReader& top, ParticlesConfig& p, double implied_spacing) {
  const TableReader r = top.subTable("particles");
  r.expectKeys({"spacing", "wall_layers", "jitter", "jitter_seed", "packing"});
  // green_water.resolution implies the spacing (readGreenWater refuses a contradicting one).
  p.spacing = implied_spacing > 0.0 && !r.has("spacing")
                  ? implied_spacing
                  : r.requiredNumber("spacing", in(0.0, ParticlesConfig::kMaxSpacing, "(]"));
  p.wall_layers = r.integer("wall_layers", p.wall_layers, 1, 6);
  // Up to 0.075 l0: two fluid neighbours l0 apart stay at least 0.85 l0 apart (the default
  // collision distance), a fluid particle at least 0.925 l0 from a wall's first layer, so
  // the first step sees a disturbed lattice, not collisions.
  p.jitter = r.number("jitter", p.jitter, in(0.0, 0.075, "[]"));
  p.jitter_seed = r.integer("jitter_seed", p.jitter_seed, 0, 2147483647);
  p.packing = r.choice("packing", p.packing, {"square", "hexagonal"});
}

void readTime(const TableReader& top, TimeConfig& t) {
  const TableReader r = top.subTable("time");
  r.expectKeys({"step", "end", "output_interval", "snapshot_interval", "courant_max",
                "courant_action", "step_min", "checkpoint_interval", "checkpoint_wall_interval"});
  t.step = r.requiredNumber("step", in(TimeConfig::kMinStep, TimeConfig::kMaxStep, "[]"));
  Range end_range = in(t.step, TimeConfig::kMaxEnd, "[]");
  end_range.lo_name = "time.step";
  t.end = r.requiredNumber("end", end_range);
  // The run counts its steps in a 64-bit integer; past kMaxSteps no machine finishes it.
  if (t.end / t.step > TimeConfig::kMaxSteps) {
    char what[160];
    std::snprintf(what, sizeof what,
                  " = %g s is %.3g steps of time.step = %g s, more than any run can take (at "
                  "most %.0e): a shorter end or a longer step",
                  t.end, t.end / t.step, t.step, TimeConfig::kMaxSteps);
    r.fail("end", r.path("end") + what);
  }
  t.output_interval =
      r.number("output_interval", t.output_interval, in(0.0, TimeConfig::kMaxEnd, "(]"));
  t.snapshot_interval =
      r.number("snapshot_interval", t.snapshot_interval, in(0.0, TimeConfig::kMaxEnd, "[]"));
  t.courant_max = r.number("courant_max", t.courant_max, in(0.0, 1.0, "(]"));
  t.courant_action = r.choice("courant_action", t.courant_action, {"warn", "adapt", "stop"});
  Range step_min_range = in(0.0, t.step, "(]");
  step_min_range.hi_name = "time.step";
  t.step_min = r.number("step_min", std::min(t.step_min, t.step), step_min_range);
  t.checkpoint_interval =
      r.number("checkpoint_interval", t.checkpoint_interval, in(0.0, TimeConfig::kMaxEnd, "[]"));
  t.checkpoint_wall_interval = r.number("checkpoint_wall_interval", t.checkpoint_wall_interval,
                                        in(0.0, TimeConfig::kMaxWallInterval, "[]"));
}

void readPhysics(const TableReader& top, PhysicsConfig& p) {
  const TableReader r = top.subTable("physics");
  r.expectKeys({"density", "kinematic_viscosity", "gravity", "gravity_ramp"});
  p.density = r.number("density", p.density, in(0.0, PhysicsConfig::kMaxDensity, "(]"));
  p.kinematic_viscosity = r.number("kinematic_viscosity", p.kinematic_viscosity,
                                   in(0.0, PhysicsConfig::kMaxViscosity, "[]"));
  p.gravity = r.point("gravity", p.gravity,
                      in(-PhysicsConfig::kMaxGravity, PhysicsConfig::kMaxGravity, "[]"));
  p.gravity_ramp = r.number("gravity_ramp", p.gravity_ramp, in(0.0, TimeConfig::kMaxEnd, "[]"));
}

/// [settle], after [time]: its time becomes whole steps of time.step (at most
/// kMaxTime / TimeConfig::kMinStep = 1e12, which a long holds).
void readSettle(const TableReader& top, SettleConfig& s, double step) {
  const TableReader r = top.subTable("settle");
  r.expectKeys({"time", "damping_time", "free_time"});
  s.time = r.number("time", s.time, in(0.0, SettleConfig::kMaxTime, "[]"));
  s.damping_time = r.number("damping_time", s.damping_time, in(0.0, SettleConfig::kMaxTime, "(]"));
  // Below settle.time while there is a settling; with time = 0 (settling off, as one --set
  // can make it) it is left unused.
  Range free_range = s.time > 0.0 ? in(0.0, s.time, "[)") : in(0.0, SettleConfig::kMaxTime, "[]");
  free_range.hi_name = "settle.time";
  s.free_time = r.number("free_time", s.free_time, free_range);
  // In whole steps too: rounded, a free_time just under time could leave no step damped.
  const long steps = s.steps(step);
  if (steps > 0 && s.freeSteps(step) >= steps) {
    char what[256];
    std::snprintf(what, sizeof what,
                  " = %g s is %ld whole steps of time.step = %g s, all of settle.time's %ld: "
                  "at least one step must be damped (a shorter free_time)",
                  s.free_time, s.freeSteps(step), step, steps);
    r.fail("free_time", r.path("free_time") + what);
  }
}

void readMethod(const TableReader& top, Method& m) {
  const TableReader r = top.subTable("method");
  r.expectKeys(
      {"re_small",           "re_large",          "pressure_gradient",    "source_pnd",
       "source_velocity",    "compressibility",   "disturbance_speed",    "surface_beta",
       "surface_delta",      "wall_surface",      "surface_hysteresis",   "negative_pressure",
       "dummy_in_gradient",  "collision",         "collision_distance",   "collision_restitution",
       "ppe_tolerance",      "ppe_initial_guess", "ppe_max_iterations",   "ppe_max_failures",
       "ppe_preconditioner", "ppe_coarse_size",   "ppe_coarse_reuse",     "neighbor_skin",
       "particle_order",     "shifting",          "shifting_coefficient", "surface_band",
       "ppe_laplacian"});
  m.re_small = r.number("re_small", m.re_small, in(1.5, 5.0, "[]"));
  Range re_large_range = in(m.re_small, 6.0, "[]");
  re_large_range.lo_name = "method.re_small";
  m.re_large = r.number("re_large", std::max(m.re_large, m.re_small), re_large_range);
  m.pressure_gradient = r.choiceOf("pressure_gradient", m.pressure_gradient);
  m.source_pnd = r.choiceOf("source_pnd", m.source_pnd);
  m.source_velocity = r.choiceOf("source_velocity", m.source_velocity);
  m.compressibility =
      r.number("compressibility", m.compressibility, in(0.0, kMaxCompressibility, "[]"));
  m.disturbance_speed =
      r.number("disturbance_speed", m.disturbance_speed, in(0.0, kMaxDisturbanceSpeed, "(]"));
  m.surface_beta = r.number("surface_beta", m.surface_beta, in(0.0, 1.0, "()"));
  m.surface_delta = r.number("surface_delta", m.surface_delta, in(0.0, 5.0, "[]"));
  m.wall_surface = r.choiceOf("wall_surface", m.wall_surface);
  m.surface_hysteresis = r.number("surface_hysteresis", m.surface_hysteresis, in(0.0, 0.2, "[]"));
  m.surface_band = r.number("surface_band", m.surface_band, in(0.0, 0.1, "[]"));
  // Below pnd0 as well: a band reaching it would take in submerged particles (a wall
  // particle under wall_surface = "pnd", which has no centroid test, sits at pnd ≈ pnd0).
  if (m.surface_band > 0.0 && m.surface_beta + m.surface_band >= 1.0) {
    char what[256];
    std::snprintf(what, sizeof what,
                  " = %g with surface_beta = %g reaches pnd0 (beta + band = %g): the band must "
                  "end below 1, surface_band < 1 - surface_beta = %g",
                  m.surface_band, m.surface_beta, m.surface_beta + m.surface_band,
                  1.0 - m.surface_beta);
    r.fail("surface_band", r.path("surface_band") + what);
  }
  if (m.surface_band > 0.0 && m.surface_hysteresis > 0.0)
    r.fail("surface_band",
           r.path("surface_band") + " and " + r.path("surface_hysteresis") +
               " are two treatments of the same threshold and cannot both be on: set one to 0");
  m.ppe_laplacian = r.choiceOf("ppe_laplacian", m.ppe_laplacian);
  m.negative_pressure = r.choiceOf("negative_pressure", m.negative_pressure);
  m.dummy_in_gradient = r.choiceOf("dummy_in_gradient", m.dummy_in_gradient);
  m.shifting = r.choiceOf("shifting", m.shifting);
  // "fixed" moves a particle δ off its lattice node by about 1.96 A δ back (the lattice
  // gain of ⟨∇C⟩): past its node, and growing, for A ≳ 1; A <= 0.5 keeps it on its side.
  // Its default is small; "velocity" scales with the Courant number and takes DualSPHysics'.
  const bool fixed_shift = m.shifting == Shifting::fixed;
  Range shift_range = in(0.0, fixed_shift ? 0.5 : 10.0, "[]");
  if (fixed_shift) shift_range.hi_name = "the stable limit of \"fixed\" shifting";
  m.shifting_coefficient =
      r.number("shifting_coefficient",
               fixed_shift ? kFixedShiftingCoefficient : m.shifting_coefficient, shift_range);
  m.collision = r.choiceOf("collision", m.collision);
  m.collision_distance = r.number("collision_distance", m.collision_distance, in(0.0, 1.0, "()"));
  m.collision_restitution =
      r.number("collision_restitution", m.collision_restitution, in(0.0, 1.0, "[]"));
  m.ppe_tolerance = r.number("ppe_tolerance", m.ppe_tolerance, in(0.0, 1e-2, "(]"));
  m.ppe_initial_guess = r.choiceOf("ppe_initial_guess", m.ppe_initial_guess);
  m.ppe_max_iterations =
      r.integer("ppe_max_iterations", m.ppe_max_iterations, 1, std::numeric_limits<int>::max());
  m.ppe_max_failures =
      r.integer("ppe_max_failures", m.ppe_max_failures, 0, std::numeric_limits<int>::max());
  m.ppe_preconditioner = r.choiceOf("ppe_preconditioner", m.ppe_preconditioner);
  m.ppe_coarse_size = r.number("ppe_coarse_size", m.ppe_coarse_size, in(1.0, 64.0, "[]"));
  m.ppe_coarse_reuse = r.integer("ppe_coarse_reuse", m.ppe_coarse_reuse, 1, 1000);
  m.neighbor_skin = r.number("neighbor_skin", m.neighbor_skin, in(0.0, 2.0, "[]"));
  m.particle_order = r.choiceOf("particle_order", m.particle_order);
}

void readDomain(const TableReader& top, DomainConfig& d) {
  const TableReader r = top.subTable("domain");
  r.expectKeys({"min", "max", "max_outside_fraction"});
  if (r.has("min") != r.has("max")) {
    r.fail(r.has("min") ? "min" : "max", "domain.min and domain.max must be given together");
  }
  d.has_bounds = r.has("min");
  if (d.has_bounds) {
    d.min = r.requiredPoint("min");
    d.max = r.requiredPoint("max");
    if (!(d.max[0] > d.min[0] && d.max[1] > d.min[1])) {
      r.fail("max", "domain.max " + formatPoint(d.max) + " must be > domain.min " +
                        formatPoint(d.min) + " in both x and y");
    }
  }
  d.max_outside_fraction =
      r.number("max_outside_fraction", d.max_outside_fraction, in(0.0, 1.0, "[]"));
}

void readOutput(const TableReader& top, OutputConfig& o) {
  const TableReader r = top.subTable("output");
  r.expectKeys({"vtk", "log_every_step", "width"});
  o.vtk = r.boolean("vtk", o.vtk);
  o.log_every_step = r.boolean("log_every_step", o.log_every_step);
  o.width = r.number("width", o.width, in(0.0, toml_reader::kMaxCoordinate, "[]"));
}

/// Fails when `name` was already used by an earlier element of the same array.
void checkUnique(const TableReader& r, const std::string& name, const std::string& what,
                 std::vector<std::pair<std::string, int>>& seen) {
  for (const auto& [other, line] : seen) {
    if (other == name) {
      r.fail("name", what + " name " + inQuotes(name) + " is used twice (first at line " +
                         std::to_string(line) + ")");
    }
  }
  seen.emplace_back(name, r.line());
}

FluidRegion readFluid(const TableReader& r) {
  r.expectKeys({"name", "velocity", "box", "polygon"}, [](std::string_view key) {
    return key == "tank" || key == "shapes" ? "a fluid region is exactly one box or polygon" : "";
  });
  FluidRegion f;
  f.name = readName(r, false);
  f.line = r.line();
  f.velocity =
      r.point("velocity", f.velocity, in(-FluidRegion::kMaxSpeed, FluidRegion::kMaxSpeed, "[]"));
  const auto keys = presentShapeKeys(r, {"box", "polygon"});
  if (keys.empty()) r.failHere("fluid " + inQuotes(f.name) + " has no shape: give box or polygon");
  if (keys.size() > 1) {
    r.fail(keys[1], "fluid " + inQuotes(f.name) + " has both box and polygon: give exactly one");
  }
  f.shape = readShape(r, keys[0]);
  return f;
}

Body readBody(const TableReader& r) {
  static const std::vector<std::string_view> kinds = {"box", "tank", "polygon"};
  r.expectKeys({"name", "box", "tank", "polygon", "shapes"});
  Body b;
  b.name = readName(r, false);
  b.line = r.line();
  for (const auto k : presentShapeKeys(r, kinds)) b.shapes.push_back(readShape(r, k));
  for (const TableReader& s : r.tableArray("shapes")) {
    s.expectKeys(kinds);
    const auto keys = presentShapeKeys(s, kinds);
    if (keys.size() != 1)
      s.failHere(s.tablePath() + " must hold exactly one of box, tank, polygon");
    b.shapes.push_back(readShape(s, keys[0]));
  }
  if (b.shapes.empty()) {
    r.failHere("body " + inQuotes(b.name) + " has no shape: give box, tank, polygon or shapes");
  }
  return b;
}

void readRegion(const TableReader& r, ProbeConfig& p) {
  const TableReader region = r.subTable("region");
  region.expectKeys({"min", "max"});
  p.has_region = true;
  p.region_min = region.requiredPoint("min");
  p.region_max = region.requiredPoint("max");
}

ProbeConfig readProbe(const TableReader& r) {
  static const std::vector<std::pair<std::string_view, std::vector<std::string_view>>> by_type = {
      {"force", {"body", "region"}},
      {"pressure", {"point", "from", "radius"}},
      {"elevation", {"x", "width", "measure"}},
      {"volume", {"region"}},
      {"front", {}}};
  ProbeConfig p;
  r.required("type");
  p.type = r.choice("type", "", {"force", "pressure", "elevation", "volume", "front"});
  std::vector<std::string_view> known = {"name", "type"};
  for (const auto& [type, keys] : by_type) {
    if (type == p.type) known.insert(known.end(), keys.begin(), keys.end());
  }
  r.expectKeys(known, [&](std::string_view key) {
    std::string users;
    for (const auto& [type, keys] : by_type) {
      if (std::find(keys.begin(), keys.end(), key) != keys.end()) {
        users += (users.empty() ? "" : ", ") + inQuotes(type);
      }
    }
    return users.empty() ? users : "used by type " + users + ", not " + inQuotes(p.type);
  });
  p.name = readName(r, true);
  p.line = r.line();
  if (p.type == "force") {
    p.body = r.requiredString("body");
    if (r.has("region")) readRegion(r, p);
  } else if (p.type == "pressure") {
    p.point = r.requiredPoint("point");
    p.from = r.choice("from", p.from, {"fluid", "wall", "all"});
    p.radius = r.number("radius", p.radius, in(0.0, ProbeConfig::kMaxRadius, "(]"));
  } else if (p.type == "elevation") {
    p.x = r.requiredNumber("x", toml_reader::coordinateRange());
    p.width = r.number("width", p.width, in(0.0, ProbeConfig::kMaxRadius, "(]"));
    p.measure = r.choice("measure", p.measure, {"column", "highest"});
  } else if (p.type == "volume") {
    r.required("region");
    readRegion(r, p);
  }
  return p;
}

/// The elements of the array `key` of the generated document, each named in messages as an
/// override addresses it, by its name ("probe.wall_a0.radius").
std::vector<TableReader> generatedTables(const TableReader& generated, std::string_view key) {
  std::vector<TableReader> out;
  const toml::node* node = generated.get(key);
  if (!node) return out;
  for (const toml::node& element : *node->as_array()) {
    const toml::table* t = element.as_table();
    if (!t) {  // an override replaced the element itself (probe.wall_a0=3)
      generated.origins().fail(&element, std::string(key) + " elements must be tables, got " +
                                             toml_reader::typeName(element));
    }
    const auto name = t->get_as<std::string>("name");
    out.emplace_back(t, std::string(key) + "." + (name ? **name : std::string("?")),
                     "[[" + std::string(key) + "]]", generated.origins());
  }
  return out;
}

CaseConfig buildCase(const toml::table& root, const Origins& origins,
                     const std::vector<std::string>& deferred) {
  const TableReader top(&root, "", "the top level", origins);
  top.expectKeys({"case", "particles", "time", "physics", "settle", "method", "domain", "output",
                  "fluid", "body", "probe", "green_water"});
  CaseConfig c;
  c.source_file = origins.file();
  readCaseTable(top, c);
  // [green_water] (green_water.hpp) stands for fluids, bodies and probes that come first.
  const std::optional<GreenWaterConfig> green_water = readGreenWater(top);
  readParticles(top, c.particles, green_water ? greenWaterSpacing(*green_water) : 0.0);
  readTime(top, c.time);
  readPhysics(top, c.physics);
  readSettle(top, c.settle, c.time.step);
  readMethod(top, c.method);
  readDomain(top, c.domain);
  readOutput(top, c.output);

  // The elements [green_water] generates are read back from their TOML, as the file's are,
  // after the overrides that name them (`deferred`) are applied: one validation for both.
  GreenWaterParts expanded;
  c.green_water = green_water;
  if (green_water) {
    expanded = expandGreenWater(*green_water, c.particles.spacing);
    // The generated fluids lie in the generated tank by construction, but a [domain] given
    // beside [green_water] may still cut them (found by the fuzzer: the case as run, with the
    // fluids written out, was then refused).
    checkGeneratedInDomain(c, expanded, top);
  }
  toml::table generated_doc = toml_reader::parseDocument(
      elementsToToml(expanded.fluids, expanded.bodies, expanded.probes), origins.file());
  Origins generated_origins(origins.file(), green_water ? green_water->line : 1);
  for (const std::string& o : deferred) {
    applyToGenerated(generated_doc, root, o, generated_origins);
  }
  const TableReader generated(&generated_doc, "", "[green_water]", generated_origins);

  std::vector<TableReader> fluid_tables = generatedTables(generated, "fluid");
  std::vector<TableReader> body_tables = generatedTables(generated, "body");
  std::vector<TableReader> probe_tables = generatedTables(generated, "probe");
  // The file's elements come after the generated ones (docs/case-format.md).
  for (const TableReader& r : top.tableArray("fluid")) fluid_tables.push_back(r);
  for (const TableReader& r : top.tableArray("body")) body_tables.push_back(r);
  for (const TableReader& r : top.tableArray("probe")) probe_tables.push_back(r);
  if (fluid_tables.empty()) {
    top.fail("fluid", "the case has no [[fluid]]: at least one fluid region is required");
  }
  std::vector<std::pair<std::string, int>> seen;
  for (const TableReader& r : fluid_tables) {
    c.fluids.push_back(readFluid(r));
    checkUnique(r, c.fluids.back().name, "fluid", seen);
  }
  seen.clear();
  for (const TableReader& r : body_tables) {
    c.bodies.push_back(readBody(r));
    checkUnique(r, c.bodies.back().name, "body", seen);
  }
  seen.clear();
  for (const TableReader& r : probe_tables) {
    c.probes.push_back(readProbe(r));
    checkUnique(r, c.probes.back().name, "probe", seen);
  }
  checkGeometry(c, fluid_tables, probe_tables);
  return c;
}

}  // namespace

CaseConfig loadCaseFromString(std::string_view text, const std::string& source_name,
                              const std::vector<std::string>& overrides) {
  if (text.size() > kMaxCaseBytes) {
    throw CaseError(
        source_name, 0,
        "case file is too large (" + std::to_string(text.size()) + " bytes; the limit is 16 MiB)");
  }
  toml::table root = toml_reader::parseDocument(text, source_name);
  Origins origins(source_name);
  std::vector<std::string> deferred;  // overrides of generated elements, applied after expansion
  for (const auto& o : overrides) {
    if (namesAbsentElement(root, o)) {
      deferred.push_back(o);
    } else {
      toml_reader::applyOverride(root, o, origins);
    }
  }
  return buildCase(root, origins, deferred);
}

CaseConfig loadCase(const std::string& path, const std::vector<std::string>& overrides) {
  auto fail = [&](const std::string& why) {
    throw CaseError(path, 0, "cannot open case file (" + why + ")");
  };
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(std::strerror(EISDIR));
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) fail(std::strerror(errno));
  std::string text;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxCaseBytes) {
    std::fclose(f);
    throw CaseError(
        path, 0,
        "case file is too large (" + std::to_string(size) + " bytes; the limit is 16 MiB)");
  }
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0 && text.size() <= kMaxCaseBytes) {
    text.append(buf, n);
  }
  const bool read_error = std::ferror(f) != 0;
  std::fclose(f);
  if (read_error) fail("read error");
  CaseConfig c = loadCaseFromString(text, path, overrides);
  c.source_file = path;
  return c;
}

CaseConfig loadCaseAsRun(std::string_view text, const std::string& source_name) {
  CaseConfig c = loadCaseFromString(text, source_name);
  const bool has_measure =
      text.starts_with("measure =") || text.find("\nmeasure =") != std::string_view::npos;
  if (!has_measure)
    for (ProbeConfig& p : c.probes)
      if (p.type == "elevation") p.measure = "highest";
  return c;
}

}  // namespace greenmps
