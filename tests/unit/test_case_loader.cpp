// Case loader: values and defaults, every error class with its exact FILE:LINE, overrides,
// and the caseToToml round trip.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "case/case_loader.hpp"
#include "case/case_writer.hpp"
#include "case/toml_reader.hpp"

namespace greenmps {
namespace {

TEST(ParseDocument, HeadersToml3AssumesValidAreRefusedFirst) {
  // toml++ 3.3.0 assumes these away (undefined behaviour, marzer/tomlplusplus#301): the
  // pre-scan refuses them at their line.
  for (const char* text : {"a = 1\n\n[[=\n", "[[[1]]]\n", "[ =]\n", "x = 1\n[[\n"}) {
    try {
      toml_reader::parseDocument(text, "t.toml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const CaseError& e) {
      EXPECT_NE(e.message().find("expected bare key starting character"), std::string::npos);
    }
  }
  try {
    toml_reader::parseDocument("a = 1\n\n[[=\n", "t.toml");
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 3);
  }
}

TEST(ParseDocument, ValidDocumentsWithBracketsAtLineStartPass) {
  // Arrays of arrays and of inline tables, brackets in strings and comments, quoted and
  // spaced header keys: valid TOML the pre-scan must leave to the parser.
  const char* text = R"(v = [
  [1, 2],
  [[3], [4]],
  [{ a = 1 }],
]
s = """
[[= not a header
[ neither"""
l = '''
[[['''
t = "[[="   # [[= in a comment
[ "quoted key" ]
[[ arr ]]
[[ 'lit' ]]
[a.b]
)";
  const toml::table t = toml_reader::parseDocument(text, "t.toml");
  EXPECT_EQ(t["v"].as_array()->size(), 3u);
  EXPECT_EQ(t["t"].value<std::string>().value_or(""), "[[=");
}

/// The raw string without its first newline, so that line 1 is the line after R"(.
std::string doc(std::string_view text) {
  if (!text.empty() && text.front() == '\n') text.remove_prefix(1);
  return std::string(text);
}

/// A minimal valid case, 10 lines; tests append to it.
const std::string kMinimal = doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
[time]
step = 1e-4
end = 0.1
[[fluid]]
name = "water"
box = { min = [0, 0], max = [0.5, 0.5] }
)");

/// Loads `text` and returns the CaseError; fails the test when it loads.
CaseError loadError(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    loadCaseFromString(text, "case.toml", overrides);
  } catch (const CaseError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a CaseError for:\n" << text;
  return CaseError("", -1, "");
}

#define EXPECT_CASE_ERROR(text, expected) EXPECT_STREQ(loadError(text).what(), expected)

const std::string kRich = doc(R"(
# the green-water tank, reduced
[case]
name = "green_water-C4.v1"
description = "wet dam break"

[particles]
spacing = 0.001875
wall_layers = 4

[time]
step = 1e-4
end = 2
output_interval = 2e-3
snapshot_interval = 0
courant_max = 0.25
courant_action = "adapt"
step_min = 1e-6

[physics]
density = 1000
kinematic_viscosity = 0
gravity = [0.5, -9.80665]

[method]
re_small = 2.4
re_large = 3.1
pressure_gradient = "difference"
source_pnd = "predicted"
source_velocity = "start"
compressibility = 0
disturbance_speed = 2.5
surface_beta = 0.97
surface_delta = 0.25
dummy_in_gradient = "zero"
shifting = "velocity"
shifting_coefficient = 1.5
collision = "none"
collision_distance = 0.45
collision_restitution = 0
ppe_tolerance = 1e-9
ppe_max_iterations = 500
ppe_preconditioner = "none"
neighbor_skin = 0

[domain]
min = [-0.1, -0.1]
max = [1.1, 0.6]
max_outside_fraction = 0.05

[output]
vtk = false
log_every_step = false
width = 0.3

[[fluid]]
name = "reservoir"
box = { min = [0, 0], max = [0.3, 0.3] }

[[fluid]]
name = "downstream"
velocity = [0.1, 0]
polygon = [[0.3, 0], [0.8, 0], [0.8, 0.12], [0.3, 0.12]]

[[body]]
name = "tank"
tank = { min = [0, 0], max = [1, 0.45] }

[[body]]
name = "structure"
shapes = [
  { box = { min = [0.8, 0], max = [1, 0.15] } },
  { polygon = [[0.98, 0.15], [1, 0.15], [1, 0.3]] },
]

[[probe]]
name = "deck_b0"
type = "force"
body = "structure"
region = { min = [0.8, 0.14], max = [0.98, 0.16] }

[[probe]]
name = "wall_a0"
type = "force"
body = "structure"

[[probe]]
name = "pressure_c0"
type = "pressure"
point = [0.98, 0.16]
from = "wall"
radius = 3

[[probe]]
name = "wave_wp0"
type = "elevation"
x = 0.7
width = 1.5

[[probe]]
name = "volume_r0"
type = "volume"
region = { min = [0.8, 0.15], max = [0.98, 1] }

[[probe]]
name = "front"
type = "front"
)");

TEST(CaseLoader, RichCaseLoadsEveryValue) {
  const CaseConfig c = loadCaseFromString(kRich, "rich.toml");
  EXPECT_EQ(c.source_file, "rich.toml");
  EXPECT_EQ(c.name, "green_water-C4.v1");
  EXPECT_EQ(c.description, "wet dam break");
  EXPECT_EQ(c.particles.spacing, 0.001875);
  EXPECT_EQ(c.particles.wall_layers, 4);
  EXPECT_EQ(c.time.step, 1e-4);
  EXPECT_EQ(c.time.end, 2.0);  // an integer where a float is expected
  EXPECT_EQ(c.time.output_interval, 2e-3);
  EXPECT_EQ(c.time.snapshot_interval, 0.0);
  EXPECT_EQ(c.time.courant_max, 0.25);
  EXPECT_EQ(c.time.courant_action, "adapt");
  EXPECT_EQ(c.time.step_min, 1e-6);
  EXPECT_EQ(c.physics.density, 1000.0);
  EXPECT_EQ(c.physics.kinematic_viscosity, 0.0);
  EXPECT_EQ(c.physics.gravity, (Point2{0.5, -9.80665}));
  EXPECT_EQ(c.method.re_small, 2.4);
  EXPECT_EQ(c.method.re_large, 3.1);
  EXPECT_EQ(c.method.pressure_gradient, PressureGradient::difference);
  EXPECT_EQ(c.method.source_pnd, SourcePnd::predicted);
  EXPECT_EQ(c.method.source_velocity, SourceVelocity::start);
  EXPECT_EQ(c.method.compressibility, 0.0);
  EXPECT_EQ(c.method.disturbance_speed, 2.5);
  EXPECT_EQ(c.method.surface_beta, 0.97);
  EXPECT_EQ(c.method.surface_delta, 0.25);
  EXPECT_EQ(c.method.dummy_in_gradient, DummyInGradient::zero);
  EXPECT_EQ(c.method.shifting, Shifting::velocity);
  EXPECT_EQ(c.method.shifting_coefficient, 1.5);
  EXPECT_EQ(c.method.collision, Collision::none);
  EXPECT_EQ(c.method.collision_distance, 0.45);
  EXPECT_EQ(c.method.collision_restitution, 0.0);
  EXPECT_EQ(c.method.ppe_tolerance, 1e-9);
  EXPECT_EQ(c.method.ppe_max_iterations, 500);
  EXPECT_EQ(c.method.ppe_preconditioner, PpePreconditioner::none);
  EXPECT_EQ(c.method.neighbor_skin, 0.0);
  EXPECT_TRUE(c.domain.has_bounds);
  EXPECT_EQ(c.domain.min, (Point2{-0.1, -0.1}));
  EXPECT_EQ(c.domain.max, (Point2{1.1, 0.6}));
  EXPECT_EQ(c.domain.max_outside_fraction, 0.05);
  EXPECT_FALSE(c.output.vtk);
  EXPECT_FALSE(c.output.log_every_step);
  EXPECT_EQ(c.output.width, 0.3);

  ASSERT_EQ(c.fluids.size(), 2u);
  EXPECT_EQ(c.fluids[0].name, "reservoir");
  EXPECT_EQ(c.fluids[0].line, 55);
  EXPECT_EQ(c.fluids[0].velocity, (Point2{0.0, 0.0}));
  EXPECT_EQ(c.fluids[0].shape.kind, "box");
  EXPECT_EQ(c.fluids[0].shape.line, 57);
  EXPECT_EQ(c.fluids[0].shape.max, (Point2{0.3, 0.3}));
  EXPECT_EQ(c.fluids[1].velocity, (Point2{0.1, 0.0}));
  EXPECT_EQ(c.fluids[1].shape.kind, "polygon");
  EXPECT_EQ(c.fluids[1].shape.line, 62);
  ASSERT_EQ(c.fluids[1].shape.points.size(), 4u);
  EXPECT_EQ(c.fluids[1].shape.points[2], (Point2{0.8, 0.12}));

  ASSERT_EQ(c.bodies.size(), 2u);
  EXPECT_EQ(c.bodies[0].name, "tank");
  EXPECT_EQ(c.bodies[0].line, 64);
  ASSERT_EQ(c.bodies[0].shapes.size(), 1u);
  EXPECT_EQ(c.bodies[0].shapes[0].kind, "tank");
  EXPECT_EQ(c.bodies[0].shapes[0].line, 66);
  EXPECT_EQ(c.bodies[0].shapes[0].max, (Point2{1.0, 0.45}));
  ASSERT_EQ(c.bodies[1].shapes.size(), 2u);
  EXPECT_EQ(c.bodies[1].shapes[0].kind, "box");
  EXPECT_EQ(c.bodies[1].shapes[0].line, 71);
  EXPECT_EQ(c.bodies[1].shapes[1].kind, "polygon");
  EXPECT_EQ(c.bodies[1].shapes[1].line, 72);

  ASSERT_EQ(c.probes.size(), 6u);
  const ProbeConfig& deck = c.probes[0];
  EXPECT_EQ(deck.line, 75);
  EXPECT_EQ(deck.type, "force");
  EXPECT_EQ(deck.body, "structure");
  EXPECT_TRUE(deck.has_region);
  EXPECT_EQ(deck.region_min, (Point2{0.8, 0.14}));
  EXPECT_EQ(deck.region_max, (Point2{0.98, 0.16}));
  EXPECT_FALSE(c.probes[1].has_region);
  const ProbeConfig& pressure = c.probes[2];
  EXPECT_EQ(pressure.point, (Point2{0.98, 0.16}));
  EXPECT_EQ(pressure.from, "wall");
  EXPECT_EQ(pressure.radius, 3.0);
  EXPECT_EQ(c.probes[3].type, "elevation");
  EXPECT_EQ(c.probes[3].x, 0.7);
  EXPECT_EQ(c.probes[3].width, 1.5);
  EXPECT_TRUE(c.probes[4].has_region);
  EXPECT_EQ(c.probes[4].region_max, (Point2{0.98, 1.0}));
  EXPECT_EQ(c.probes[5].type, "front");
}

TEST(CaseLoader, MinimalCaseFillsDefaults) {
  const CaseConfig c = loadCaseFromString(kMinimal, "min.toml");
  EXPECT_EQ(c.description, "");
  EXPECT_EQ(c.particles.wall_layers, 3);
  EXPECT_EQ(c.particles.jitter, 0.0);  // the lattice as generated: no ensemble perturbation
  EXPECT_EQ(c.time.output_interval, 1e-3);
  EXPECT_EQ(c.time.snapshot_interval, 0.05);
  EXPECT_EQ(c.time.courant_max, 0.2);
  EXPECT_EQ(c.time.courant_action, "warn");
  EXPECT_EQ(c.time.step_min, 1e-7);
  EXPECT_EQ(c.physics.density, 1001.0);
  EXPECT_EQ(c.physics.kinematic_viscosity, 1e-6);
  EXPECT_EQ(c.physics.gravity, (Point2{0.0, -9.81}));
  const Method def;
  EXPECT_EQ(c.method.re_small, def.re_small);
  EXPECT_EQ(c.method.re_large, def.re_large);
  EXPECT_EQ(c.method.pressure_gradient, PressureGradient::sum);
  EXPECT_EQ(c.method.source_pnd, SourcePnd::start);
  EXPECT_EQ(c.method.source_velocity, SourceVelocity::predicted);
  EXPECT_EQ(c.method.compressibility, 1e-8);
  EXPECT_EQ(c.method.collision, Collision::koshizuka);
  EXPECT_EQ(c.method.ppe_tolerance, 1e-8);
  EXPECT_EQ(c.method.ppe_max_iterations, 2000);
  EXPECT_EQ(c.method.ppe_preconditioner, PpePreconditioner::two_level);
  EXPECT_EQ(c.method.neighbor_skin, 0.3);
  EXPECT_FALSE(c.domain.has_bounds);
  EXPECT_EQ(c.domain.max_outside_fraction, 0.01);
  EXPECT_TRUE(c.output.vtk);
  EXPECT_TRUE(c.output.log_every_step);
  EXPECT_EQ(c.output.width, 0.0);  // per unit width only
  EXPECT_TRUE(c.bodies.empty());
  EXPECT_TRUE(c.probes.empty());
  ASSERT_EQ(c.fluids.size(), 1u);
  EXPECT_EQ(c.fluids[0].line, 8);
  EXPECT_EQ(c.fluids[0].shape.line, 10);
}

TEST(CaseLoader, SyntaxErrorNamesTheLine) {
  const CaseError e = loadError(doc(R"(
[case]
name = "t"
[time]
step = 
end = 1
)"));
  EXPECT_EQ(e.file(), "case.toml");
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(std::string(e.what()).rfind("case.toml:4: TOML syntax error: ", 0), 0u) << e.what();
  // A table defined twice is a TOML error, reported at the second definition.
  EXPECT_EQ(loadError(kMinimal + "[time]\n").line(), 11);
}

TEST(CaseLoader, NotUtf8IsASyntaxError) {
  const CaseError e = loadError("[case]\nname = \"\xff\xfe\"\n");
  EXPECT_EQ(e.line(), 2);
  EXPECT_NE(std::string(e.what()).find("TOML syntax error"), std::string::npos) << e.what();
}

TEST(CaseLoader, UnknownKeySuggestsTheNearestKey) {
  EXPECT_CASE_ERROR(kMinimal + "[method]\nre_small = 2.1\nsurface_betta = 0.9\n",
                    "case.toml:13: unknown key \"surface_betta\" in [method] "
                    "(did you mean \"surface_beta\"?)");
  EXPECT_CASE_ERROR(kMinimal + "[output]\nvtk = true\ncolour = \"red\"\n",
                    "case.toml:13: unknown key \"colour\" in [output]");
  EXPECT_CASE_ERROR(kMinimal + "[methd]\nre_small = 2.1\n",
                    "case.toml:11: unknown table [methd] (did you mean \"method\"?)");
  EXPECT_CASE_ERROR(kMinimal +
                        "[[probe]]\nname = \"e\"\ntype = \"elevation\"\nx = 0.1\n"
                        "radius = 2\n",
                    "case.toml:15: unknown key \"radius\" in [[probe]] "
                    "(used by type \"pressure\", not \"elevation\")");
  EXPECT_CASE_ERROR(doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
[time]
step = 1e-4
end = 0.1
[[fluid]]
name = "water"
box = { min = [0, 0], mx = [0.5, 0.5] }
)"),
                    "case.toml:10: unknown key \"mx\" in fluid.0.box (did you mean \"max\"?)");
}

TEST(CaseLoader, WrongTypes) {
  EXPECT_CASE_ERROR(doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
[time]
step = 1e-4
end = "1"
)"),
                    "case.toml:7: time.end must be a number, got string");
  EXPECT_CASE_ERROR(kMinimal + "[particles.extra]\n",
                    "case.toml:11: unknown key \"extra\" in "
                    "[particles]");
  EXPECT_CASE_ERROR(kMinimal + "[method]\nppe_max_iterations = 100.0\n",
                    "case.toml:12: method.ppe_max_iterations must be an integer, got float");
  EXPECT_CASE_ERROR(kMinimal + "[output]\nvtk = 1\n",
                    "case.toml:12: output.vtk must be true or false, got integer");
  EXPECT_CASE_ERROR(kMinimal + "[physics]\ngravity = [0, -9.81, 0]\n",
                    "case.toml:12: physics.gravity must be an array of 2 numbers [x, y], got an "
                    "array of 3 elements");
  EXPECT_CASE_ERROR(kMinimal + "[physics]\ngravity = [0, \"down\"]\n",
                    "case.toml:12: physics.gravity[1] must be a number, got string");
  EXPECT_CASE_ERROR("method = 3\n" + kMinimal, "case.toml:1: method must be a table, got integer");
  EXPECT_CASE_ERROR(kMinimal + "[probe]\nname = \"p\"\n",
                    "case.toml:11: probe must be an array of tables ([[probe]]), got table");
}

TEST(CaseLoader, NonFiniteNumbersAreRefused) {
  EXPECT_CASE_ERROR(kMinimal + "[physics]\ndensity = nan\n",
                    "case.toml:12: physics.density = nan must be finite");
  EXPECT_CASE_ERROR(kMinimal + "[physics]\ngravity = [0, -inf]\n",
                    "case.toml:12: physics.gravity[1] = -inf must be finite");
  EXPECT_CASE_ERROR(kMinimal + "[[probe]]\nname = \"p\"\ntype = \"elevation\"\nx = inf\n",
                    "case.toml:14: probe.0.x = inf must be finite");
}

TEST(CaseLoader, OutOfRangeValues) {
  EXPECT_CASE_ERROR(doc(R"(
[case]
name = "t"
[particles]
spacing = -0.001
)"),
                    "case.toml:4: particles.spacing = -0.001 must be > 0");
  EXPECT_CASE_ERROR(doc(R"(
[case]
name = "t"
[particles]
spacing = 2
)"),
                    "case.toml:4: particles.spacing = 2 must be <= 1");
  EXPECT_CASE_ERROR(doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
[time]
step = 1e-3
end = 1e-4
)"),
                    "case.toml:7: time.end = 1e-4 must be >= time.step (0.001)");
  EXPECT_CASE_ERROR(kMinimal + "[method]\nre_small = 3\nre_large = 2.5\n",
                    "case.toml:13: method.re_large = 2.5 must be >= method.re_small (3)");
  // "fixed" shifting past its stable limit, with the reason in the bound's name.
  EXPECT_CASE_ERROR(kMinimal + "[method]\nshifting = \"fixed\"\nshifting_coefficient = 2\n",
                    "case.toml:13: method.shifting_coefficient = 2 must be <= the stable limit "
                    "of \"fixed\" shifting (0.5)");
  EXPECT_EQ(loadCaseFromString(kMinimal + "[method]\nshifting = \"fixed\"\n", "case.toml")
                .method.shifting_coefficient,
            kFixedShiftingCoefficient);
  EXPECT_EQ(loadCaseFromString(kMinimal + "[method]\nshifting = \"velocity\"\n", "case.toml")
                .method.shifting_coefficient,
            2.0);
  EXPECT_CASE_ERROR(kMinimal + "[method]\nsurface_beta = 1\n",
                    "case.toml:12: method.surface_beta = 1 must be < 1");
  EXPECT_CASE_ERROR(kMinimal + "[method]\nppe_max_iterations = 0\n",
                    "case.toml:12: method.ppe_max_iterations = 0 must be >= 1");
  EXPECT_CASE_ERROR(kMinimal + "[domain]\nmax_outside_fraction = 1.5\n",
                    "case.toml:12: domain.max_outside_fraction = 1.5 must be <= 1");
  EXPECT_CASE_ERROR(kMinimal + "[output]\nwidth = -0.3\n",
                    "case.toml:12: output.width = -0.3 must be >= 0");
  EXPECT_CASE_ERROR(kMinimal +
                        "[[probe]]\nname = \"p\"\ntype = \"pressure\"\npoint = [0, 0]\n"
                        "radius = 0\n",
                    "case.toml:15: probe.0.radius = 0 must be > 0");
}

TEST(CaseLoader, ParticlesWallLayersAreCheckedAsIntegers) {
  const std::string head = "[case]\nname = \"t\"\n[particles]\nspacing = 0.01\n";
  EXPECT_STREQ(loadError(head + "wall_layers = 7\n").what(),
               "case.toml:5: particles.wall_layers = 7 must be <= 6");
  EXPECT_STREQ(loadError(head + "wall_layers = 3.0\n").what(),
               "case.toml:5: particles.wall_layers must be an integer, got float");
}

TEST(CaseLoader, ParticlesJitterIsBoundedAndItsSeedAnInteger) {
  const std::string head = "[case]\nname = \"t\"\n[particles]\nspacing = 0.01\n";
  EXPECT_STREQ(loadError(head + "jitter = 0.2\n").what(),
               "case.toml:5: particles.jitter = 0.2 must be <= 0.075");
  EXPECT_STREQ(loadError(head + "jitter = -0.01\n").what(),
               "case.toml:5: particles.jitter = -0.01 must be >= 0");
  EXPECT_STREQ(loadError(head + "jitter_seed = 1.5\n").what(),
               "case.toml:5: particles.jitter_seed must be an integer, got float");
}

TEST(CaseLoader, BadChoiceListsTheValidNames) {
  EXPECT_CASE_ERROR(kMinimal + "[method]\nre_small = 2.1\npressure_gradient = \"minimum\"\n",
                    "case.toml:13: method.pressure_gradient = \"minimum\" is not one of "
                    "\"difference\", \"min\", \"sum\"");
  EXPECT_CASE_ERROR(kMinimal + "[[probe]]\nname = \"p\"\ntype = \"speed\"\n",
                    "case.toml:13: probe.0.type = \"speed\" is not one of \"force\", "
                    "\"pressure\", \"elevation\", \"volume\", \"front\"");
}

TEST(CaseLoader, MissingRequiredKeys) {
  EXPECT_CASE_ERROR(doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01

[time]
end = 1
)"),
                    "case.toml:6: missing required key time.step");
  EXPECT_CASE_ERROR(doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
)"),
                    "case.toml:1: missing required key time.step");
  EXPECT_CASE_ERROR("", "case.toml:1: missing required key case.name");
  EXPECT_CASE_ERROR(kMinimal + "[[probe]]\nname = \"f\"\ntype = \"force\"\n",
                    "case.toml:11: missing required key probe.0.body");
  EXPECT_CASE_ERROR(kMinimal + "[[probe]]\ntype = \"front\"\n",
                    "case.toml:11: missing required key probe.0.name");
}

TEST(CaseLoader, GeometryIsChecked) {
  // No fluid at all.
  EXPECT_CASE_ERROR(doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
[time]
step = 1e-4
end = 0.1
)"),
                    "case.toml:1: the case has no [[fluid]]: at least one fluid region is "
                    "required");
  const std::string head = doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
[time]
step = 1e-4
end = 0.1
[[fluid]]
name = "water"
)");
  EXPECT_CASE_ERROR(head + "box = { min = [0, 0], max = [0.5, 0] }\n",
                    "case.toml:10: fluid.0.box: max [0.5, 0] must be > min [0, 0] in both x "
                    "and y");
  EXPECT_CASE_ERROR(head + "polygon = [[0, 0], [1, 1], [2, 2]]\n",
                    "case.toml:10: fluid.0.polygon has zero area");
  EXPECT_CASE_ERROR(head + "polygon = [[0, 0], [1, 1]]\n",
                    "case.toml:10: fluid.0.polygon must have at least 3 points, got 2");
  EXPECT_CASE_ERROR(head, "case.toml:8: fluid \"water\" has no shape: give box or polygon");
  EXPECT_CASE_ERROR(head +
                        "box = { min = [0, 0], max = [1, 1] }\npolygon = [[0, 0], [1, 0], "
                        "[1, 1]]\n",
                    "case.toml:11: fluid \"water\" has both box and polygon: give exactly one");
  EXPECT_CASE_ERROR(head + "tank = { min = [0, 0], max = [1, 1] }\n",
                    "case.toml:10: unknown key \"tank\" in [[fluid]] (a fluid region is "
                    "exactly one box or polygon)");
  EXPECT_CASE_ERROR(head +
                        "box = { min = [0, 0], max = [1, 1] }\n[[fluid]]\nname = \"water\"\n"
                        "box = { min = [0, 0], max = [1, 1] }\n",
                    "case.toml:12: fluid name \"water\" is used twice (first at line 8)");
  EXPECT_CASE_ERROR(head + "box = { min = [0, 0], max = [1, 1] }\n[[body]]\nname = \"b\"\n",
                    "case.toml:11: body \"b\" has no shape: give box, tank, polygon or shapes");
}

TEST(CaseLoader, FluidMustLieInsideTheTankAndDomain) {
  const std::string tank = doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
[time]
step = 1e-4
end = 0.1
[[body]]
name = "tank"
tank = { min = [0, 0], max = [0.5, 0.45] }
[[fluid]]
name = "water"
)");
  EXPECT_CASE_ERROR(tank + "box = { min = [0, 0], max = [0.6, 0.3] }\n",
                    "case.toml:13: fluid \"water\" extends outside the tank \"tank\" "
                    "(x 0.00..0.60 vs 0.00..0.50)");
  EXPECT_CASE_ERROR(tank + "polygon = [[0.1, 0], [0.4, 0], [0.2, 0.5]]\n",
                    "case.toml:13: fluid \"water\" extends outside the tank \"tank\" "
                    "(y 0.00..0.50 vs 0.00..0.45)");
  // Flush with the walls is inside; a difference beyond the tolerance shows more decimals.
  EXPECT_NO_THROW(loadCaseFromString(tank + "box = { min = [0, 0], max = [0.5, 0.3] }\n", "t"));
  EXPECT_CASE_ERROR(tank + "box = { min = [0, 0], max = [0.5001, 0.3] }\n",
                    "case.toml:13: fluid \"water\" extends outside the tank \"tank\" "
                    "(x 0.0000..0.5001 vs 0.0000..0.5000)");
  // Inside the union of two tanks: each fluid in one of them.
  EXPECT_NO_THROW(loadCaseFromString(
      tank + "box = { min = [0, 0], max = [0.5, 0.3] }\n[[body]]\nname = \"t2\"\n"
             "tank = { min = [1, 0], max = [2, 1] }\n[[fluid]]\nname = \"w2\"\n"
             "box = { min = [1.2, 0], max = [1.8, 0.5] }\n",
      "t"));
  EXPECT_CASE_ERROR(kMinimal + "[domain]\nmin = [0, 0]\nmax = [1, 0.4]\n",
                    "case.toml:10: fluid \"water\" extends outside the domain "
                    "(y 0.00..0.50 vs 0.00..0.40)");
  EXPECT_CASE_ERROR(kMinimal + "[domain]\nmin = [0, 0]\n",
                    "case.toml:12: domain.min and domain.max must be given together");
}

TEST(CaseLoader, ProbesAreChecked) {
  const std::string tank = kMinimal +
                           "[[body]]\nname = \"tank\"\ntank = { min = [0, 0], max = "
                           "[1, 1] }\n";  // lines 11-13
  EXPECT_CASE_ERROR(tank + "[[probe]]\nname = \"f\"\ntype = \"force\"\nbody = \"deck\"\n",
                    "case.toml:17: probe \"f\": there is no [[body]] named \"deck\" "
                    "(bodies: \"tank\")");
  EXPECT_CASE_ERROR(tank + "[[probe]]\nname = \"a b\"\ntype = \"front\"\n",
                    "case.toml:15: probe.0.name = \"a b\" may hold only letters, digits and _ . "
                    "- (it becomes a file name)");
  EXPECT_CASE_ERROR(tank +
                        "[[probe]]\nname = \"p\"\ntype = \"front\"\n"
                        "[[probe]]\nname = \"p\"\ntype = \"front\"\n",
                    "case.toml:18: probe name \"p\" is used twice (first at line 14)");
  EXPECT_CASE_ERROR(tank + "[[probe]]\nname = \"v\"\ntype = \"volume\"\n",
                    "case.toml:14: missing required key probe.0.region");
  EXPECT_CASE_ERROR(tank +
                        "[[probe]]\nname = \"v\"\ntype = \"volume\"\n"
                        "region = { min = [0, 0] }\n",
                    "case.toml:17: missing required key probe.0.region.max");
}

TEST(CaseLoader, MissingFileAndOversizedText) {
  try {
    loadCase("/nonexistent/dir/case.toml");
    FAIL() << "expected a CaseError";
  } catch (const CaseError& e) {
    EXPECT_STREQ(e.what(),
                 "/nonexistent/dir/case.toml:0: cannot open case file (No such file or "
                 "directory)");
    EXPECT_EQ(e.line(), 0);
  }
  const std::string dir = std::filesystem::temp_directory_path().string();
  try {
    loadCase(dir);
    FAIL() << "expected a CaseError";
  } catch (const CaseError& e) {
    EXPECT_EQ(std::string(e.what()), dir + ":0: cannot open case file (Is a directory)");
  }
  const std::string huge(16u * 1024 * 1024 + 1, ' ');
  const CaseError e = loadError(huge);
  EXPECT_STREQ(e.what(),
               "case.toml:0: case file is too large (16777217 bytes; the limit is 16 MiB)");
}

TEST(CaseLoader, LoadsFromAFile) {
  const auto path = std::filesystem::temp_directory_path() / "greenmps_test_case_loader.toml";
  {
    std::ofstream out(path);
    out << kMinimal;
  }
  const CaseConfig c = loadCase(path.string(), {"time.end=0.2"});
  EXPECT_EQ(c.source_file, path.string());
  EXPECT_EQ(c.time.end, 0.2);
  std::filesystem::remove(path);
}

TEST(CaseLoader, OverridesAreAppliedBeforeValidation) {
  const CaseConfig c = loadCaseFromString(
      kRich, "rich.toml",
      {"time.end=0.5", "method.pressure_gradient=sum", "particles.spacing=2e-3",
       "physics.gravity=[0,-1]", "probe.2.radius=2.5", "fluid.1.velocity = [1, 0]",
       "case.description=bare words", "output.vtk=true", "fluid.0.box.max.1=0.25"});
  EXPECT_EQ(c.time.end, 0.5);
  EXPECT_EQ(c.method.pressure_gradient, PressureGradient::sum);
  EXPECT_EQ(c.particles.spacing, 2e-3);
  EXPECT_EQ(c.physics.gravity, (Point2{0.0, -1.0}));
  EXPECT_EQ(c.probes[2].radius, 2.5);
  EXPECT_EQ(c.fluids[1].velocity, (Point2{1.0, 0.0}));
  EXPECT_EQ(c.description, "bare words");
  EXPECT_TRUE(c.output.vtk);
  EXPECT_EQ(c.fluids[0].shape.max, (Point2{0.3, 0.25}));
  // A table that the file lacks is created.
  const CaseConfig m = loadCaseFromString(kMinimal, "m.toml", {"method.collision=koshizuka"});
  EXPECT_EQ(m.method.collision, Collision::koshizuka);
}

/// The error that loading kRich with `overrides` gives (at line 0, an override's), or
/// "no error".
std::string richOverrideError(const std::vector<std::string>& overrides) {
  try {
    loadCaseFromString(kRich, "rich.toml", overrides);
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 0);
    return e.what();
  }
  return "no error";
}

TEST(CaseLoader, OverrideErrorsNameTheOverride) {
  const auto what = richOverrideError;
  EXPECT_EQ(what({"time.end=abc"}), "--set time.end=abc:0: time.end must be a number, got string");
  EXPECT_EQ(what({"method.pressure_gradiant=sum"}),
            "--set method.pressure_gradiant=sum:0: unknown key \"pressure_gradiant\" in [method] "
            "(did you mean \"pressure_gradient\"?)");
  EXPECT_EQ(what({"method.pressure_gradient=minimum"}),
            "--set method.pressure_gradient=minimum:0: method.pressure_gradient = \"minimum\" is "
            "not one of \"difference\", \"min\", \"sum\"");
  EXPECT_EQ(what({"particles.spacing=-1"}),
            "--set particles.spacing=-1:0: particles.spacing = -1 must be > 0");
  EXPECT_EQ(what({"probe.3.radius=2"}),
            "--set probe.3.radius=2:0: unknown key \"radius\" in [[probe]] (used by type "
            "\"pressure\", not \"elevation\")");
  EXPECT_EQ(what({"time.end"}),
            "--set time.end:0: an override must be KEY=VALUE, e.g. time.end=0.5");
  EXPECT_EQ(
      what({"probe.9.radius=2"}),
      "--set probe.9.radius=2:0: cannot set probe.9.radius: probe has 6 element(s), no index 9");
  EXPECT_EQ(what({"time.end.x=1"}),
            "--set time.end.x=1:0: cannot set time.end.x: time.end is an integer, not a table");
  EXPECT_EQ(what({"fluid.0.box={min=[0,0],max=[2,0.3]}"}),
            "--set fluid.0.box={min=[0,0],max=[2,0.3]}:0: fluid \"reservoir\" extends outside "
            "the domain (x 0.00..2.00 vs -0.10..1.10)");
  EXPECT_EQ(what({"probe.1.region.min=[0,0]"}),
            "--set probe.1.region.min=[0,0]:0: missing required key probe.1.region.max");
  EXPECT_EQ(what({"body.5.name=x"}),
            "--set body.5.name=x:0: cannot set body.5.name: body has 2 element(s), no index 5");
  // Pieces of a value the shell split (at the space of "[1, 0]") or whose braces it expanded
  // ({min=[0,0],max=[1,1]} becomes four words) say so.
  const std::string hint =
      ": the shell may have split the override at a space or expanded its braces; quote it "
      "whole, e.g. --set 'fluid.0.box = { min = [0, 0], max = [0.3, 0.6] }'";
  EXPECT_EQ(what({"fluid.1.velocity=[1,"}),
            "--set fluid.1.velocity=[1,:0: the value \"[1,\" is not TOML" + hint);
  EXPECT_EQ(what({"0]"}), "--set 0]:0: an override must be KEY=VALUE, e.g. time.end=0.5" + hint);
  EXPECT_EQ(what({"fluid.0.box=min=[0"}),
            "--set fluid.0.box=min=[0:0: the value \"min=[0\" is not TOML" + hint);
  // With several overrides, the one that is wrong is named.
  EXPECT_EQ(what({"time.end=0.5", "method.re_small=1"}),
            "--set method.re_small=1:0: method.re_small = 1 must be >= 1.5");
}

TEST(CaseLoader, OverridesAddressElementsByName) {
  // By name, as by index: probe 2 is "pressure_c0", fluid 1 "downstream".
  const CaseConfig c = loadCaseFromString(
      kRich, "rich.toml", {"probe.pressure_c0.radius=2.5", "fluid.downstream.velocity=[1,0]"});
  EXPECT_EQ(c.probes[2].radius, 2.5);
  EXPECT_EQ(c.fluids[1].velocity, (Point2{1.0, 0.0}));
  // A renamed element answers to its new name in the overrides that follow.
  const CaseConfig r =
      loadCaseFromString(kRich, "rich.toml", {"probe.front.name=surge", "probe.surge.type=front"});
  EXPECT_EQ(r.probes[5].name, "surge");
  const auto what = richOverrideError;
  // The value is checked as the file's would be, and the message uses the name given.
  EXPECT_EQ(what({"probe.pressure_c0.radius=-1"}),
            "--set probe.pressure_c0.radius=-1:0: probe.2.radius = -1 must be > 0");
  // A name that no element has lists the names there are.
  EXPECT_EQ(what({"probe.c0.radius=2"}),
            "--set probe.c0.radius=2:0: cannot set probe.c0.radius: there is no probe named "
            "\"c0\" (probes: \"deck_b0\", \"wall_a0\", \"pressure_c0\", \"wave_wp0\", "
            "\"volume_r0\", \"front\")");
  // An array of numbers has no names.
  EXPECT_EQ(what({"fluid.0.box.max.y=1"}),
            "--set fluid.0.box.max.y=1:0: cannot set fluid.0.box.max.y: fluid.0.box.max is an "
            "array, use an index");
}

/// Every field except the source lines, which differ between the file and its re-serialisation.
void expectEqualCases(const CaseConfig& a, const CaseConfig& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.particles.spacing, b.particles.spacing);
  EXPECT_EQ(a.particles.wall_layers, b.particles.wall_layers);
  EXPECT_EQ(a.particles.jitter, b.particles.jitter);
  EXPECT_EQ(a.particles.jitter_seed, b.particles.jitter_seed);
  EXPECT_EQ(a.particles.packing, b.particles.packing);
  EXPECT_EQ(a.time.step, b.time.step);
  EXPECT_EQ(a.time.end, b.time.end);
  EXPECT_EQ(a.time.output_interval, b.time.output_interval);
  EXPECT_EQ(a.time.snapshot_interval, b.time.snapshot_interval);
  EXPECT_EQ(a.time.courant_max, b.time.courant_max);
  EXPECT_EQ(a.time.courant_action, b.time.courant_action);
  EXPECT_EQ(a.time.step_min, b.time.step_min);
  EXPECT_EQ(a.physics.density, b.physics.density);
  EXPECT_EQ(a.physics.kinematic_viscosity, b.physics.kinematic_viscosity);
  EXPECT_EQ(a.physics.gravity, b.physics.gravity);
  EXPECT_EQ(a.settle.time, b.settle.time);
  EXPECT_EQ(a.settle.damping_time, b.settle.damping_time);
  EXPECT_EQ(a.settle.free_time, b.settle.free_time);
  const Method& m = a.method;
  const Method& n = b.method;
  EXPECT_EQ(m.re_small, n.re_small);
  EXPECT_EQ(m.re_large, n.re_large);
  EXPECT_EQ(m.pressure_gradient, n.pressure_gradient);
  EXPECT_EQ(m.source_pnd, n.source_pnd);
  EXPECT_EQ(m.source_velocity, n.source_velocity);
  EXPECT_EQ(m.compressibility, n.compressibility);
  EXPECT_EQ(m.disturbance_speed, n.disturbance_speed);
  EXPECT_EQ(m.surface_beta, n.surface_beta);
  EXPECT_EQ(m.surface_delta, n.surface_delta);
  EXPECT_EQ(m.wall_surface, n.wall_surface);
  EXPECT_EQ(m.surface_hysteresis, n.surface_hysteresis);
  EXPECT_EQ(m.surface_band, n.surface_band);
  EXPECT_EQ(m.ppe_laplacian, n.ppe_laplacian);
  EXPECT_EQ(m.negative_pressure, n.negative_pressure);
  EXPECT_EQ(m.dummy_in_gradient, n.dummy_in_gradient);
  EXPECT_EQ(m.shifting, n.shifting);
  EXPECT_EQ(m.shifting_coefficient, n.shifting_coefficient);
  EXPECT_EQ(m.collision, n.collision);
  EXPECT_EQ(m.collision_distance, n.collision_distance);
  EXPECT_EQ(m.collision_restitution, n.collision_restitution);
  EXPECT_EQ(m.ppe_tolerance, n.ppe_tolerance);
  EXPECT_EQ(m.ppe_max_iterations, n.ppe_max_iterations);
  EXPECT_EQ(m.ppe_preconditioner, n.ppe_preconditioner);
  EXPECT_EQ(m.neighbor_skin, n.neighbor_skin);
  EXPECT_EQ(a.domain.has_bounds, b.domain.has_bounds);
  EXPECT_EQ(a.domain.min, b.domain.min);
  EXPECT_EQ(a.domain.max, b.domain.max);
  EXPECT_EQ(a.domain.max_outside_fraction, b.domain.max_outside_fraction);
  EXPECT_EQ(a.output.vtk, b.output.vtk);
  EXPECT_EQ(a.output.log_every_step, b.output.log_every_step);
  EXPECT_EQ(a.output.width, b.output.width);
  auto expectEqualShapes = [](const Shape& s, const Shape& t) {
    EXPECT_EQ(s.kind, t.kind);
    EXPECT_EQ(s.min, t.min);
    EXPECT_EQ(s.max, t.max);
    EXPECT_EQ(s.points, t.points);
  };
  ASSERT_EQ(a.fluids.size(), b.fluids.size());
  for (std::size_t i = 0; i < a.fluids.size(); ++i) {
    EXPECT_EQ(a.fluids[i].name, b.fluids[i].name);
    EXPECT_EQ(a.fluids[i].velocity, b.fluids[i].velocity);
    expectEqualShapes(a.fluids[i].shape, b.fluids[i].shape);
  }
  ASSERT_EQ(a.bodies.size(), b.bodies.size());
  for (std::size_t i = 0; i < a.bodies.size(); ++i) {
    EXPECT_EQ(a.bodies[i].name, b.bodies[i].name);
    ASSERT_EQ(a.bodies[i].shapes.size(), b.bodies[i].shapes.size());
    for (std::size_t j = 0; j < a.bodies[i].shapes.size(); ++j) {
      expectEqualShapes(a.bodies[i].shapes[j], b.bodies[i].shapes[j]);
    }
  }
  ASSERT_EQ(a.probes.size(), b.probes.size());
  for (std::size_t i = 0; i < a.probes.size(); ++i) {
    const ProbeConfig& p = a.probes[i];
    const ProbeConfig& q = b.probes[i];
    EXPECT_EQ(p.name, q.name);
    EXPECT_EQ(p.type, q.type);
    EXPECT_EQ(p.body, q.body);
    EXPECT_EQ(p.has_region, q.has_region);
    EXPECT_EQ(p.region_min, q.region_min);
    EXPECT_EQ(p.region_max, q.region_max);
    EXPECT_EQ(p.point, q.point);
    EXPECT_EQ(p.from, q.from);
    EXPECT_EQ(p.radius, q.radius);
    EXPECT_EQ(p.x, q.x);
    EXPECT_EQ(p.width, q.width);
  }
}

TEST(CaseLoader, CaseToTomlRoundTripsExactly) {
  CaseConfig c = loadCaseFromString(kRich, "rich.toml");
  // Doubles with no short decimal form, and text that needs escaping.
  c.time.step = 1.0 / 3.0 * 1e-4;
  c.particles.jitter = 0.1 / 3.0;
  c.particles.jitter_seed = 2147483647;
  c.physics.gravity = {0.1 + 0.2, -9.81 * 1.0000001};
  c.physics.density = 1001.0;
  c.fluids[1].velocity = {-0.0, 5e-324};
  c.description = "quote \" backslash \\ tab \t newline \n unicode \xc3\xa9 \x01";
  const std::string text = caseToToml(c);
  const CaseConfig back = loadCaseFromString(text, "as-run.toml");
  expectEqualCases(c, back);
  EXPECT_EQ(std::signbit(back.fluids[1].velocity[0]), true);
  // Shortest form: what the user wrote comes back as written.
  EXPECT_NE(text.find("\nspacing = 0.001875\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\ndensity = 1001.0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("\nppe_tolerance = 1e-9\n"), std::string::npos) << text;
  // Serialising the re-read case gives the same text.
  EXPECT_EQ(caseToToml(back), text);
}

TEST(CaseLoader, CaseToTomlWritesDefaults) {
  const CaseConfig c = loadCaseFromString(kMinimal, "min.toml");
  const std::string text = caseToToml(c);
  for (const char* key :
       {"wall_layers = 3", "courant_action = \"warn\"", "re_large = 4.0",
        "ppe_max_iterations = 2000", "max_outside_fraction = 0.01", "log_every_step = true",
        "gravity = [0.0, -9.81]", "packing = \"square\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key << " missing from\n" << text;
  }
  EXPECT_EQ(text.find("[domain]\nmin"), std::string::npos);  // no bounds were given
  expectEqualCases(c, loadCaseFromString(text, "as-run.toml"));
}

// particles.packing = "hexagonal" (geometry.hpp, fitHexagonalRows): boxes only, that no body
// reaches into, each with the rows of the first, since pnd0 and λ0 are summed over one lattice.
TEST(CaseLoader, HexagonalPackingNeedsBoxesOfOneRowLattice) {
  const std::string head = doc(R"(
[case]
name = "t"
[particles]
spacing = 0.004
packing = "hexagonal"
[time]
step = 1e-4
end = 0.1
[[body]]
name = "tank"
tank = { min = [0, 0], max = [0.5, 0.2] }
[[fluid]]
name = "water"
)");  // lines 1-13
  const std::string water = head + "box = { min = [0, 0], max = [0.5, 0.12] }\n";
  EXPECT_EQ(loadCaseFromString(water, "t").particles.packing, "hexagonal");
  EXPECT_EQ(loadCaseFromString(kMinimal, "t").particles.packing, "square");
  EXPECT_CASE_ERROR("[case]\nname = \"t\"\n[particles]\nspacing = 0.01\npacking = \"hex\"\n",
                    "case.toml:5: particles.packing = \"hex\" is not one of \"square\", "
                    "\"hexagonal\"");
  EXPECT_CASE_ERROR(head + "polygon = [[0.1, 0], [0.4, 0], [0.2, 0.1]]\n",
                    "case.toml:14: fluid \"water\" is a polygon: particles.packing = "
                    "\"hexagonal\" fills boxes only; give it as a box, or use particles.packing "
                    "= \"square\"");
  // A side off the lattice lines, where the walls' faces are built, would put the rows closer
  // to a wall than a/2 + l0/2.
  EXPECT_CASE_ERROR(head + "box = { min = [0, 0], max = [0.5, 0.1221] }\n",
                    "case.toml:14: fluid \"water\": its side y = 0.1221 m is not on a multiple of "
                    "l0 = 0.004 m, where bodies' faces are built; the hexagonal rows keep a/2 and "
                    "h/2 from the walls only when the box's sides are there: move it to 0.124 m, "
                    "or use particles.packing = \"square\"");
  // One l0 square: one column and one row, a = h = l0, h/a = 1.
  EXPECT_CASE_ERROR(head + "box = { min = [0, 0], max = [0.004, 0.004] }\n",
                    "case.toml:14: fluid \"water\" fits hexagonal rows a = 1 l0 apart and h = 1 "
                    "l0, more than 10 % from the regular hexagon's (a = 1.0746 l0, h = 0.9306 l0, "
                    "h/a = 0.866): make it larger, or use particles.packing = \"square\"");
  EXPECT_CASE_ERROR(water +
                        "[[body]]\nname = \"block\"\nbox = { min = [0.2, 0.1], max = [0.3, "
                        "0.15] }\n",
                    "case.toml:14: body \"block\" (line 17) reaches into fluid \"water\": "
                    "particles.packing = \"hexagonal\" fills boxes that no body reaches into; "
                    "move the body out of the box or split the box, or use particles.packing = "
                    "\"square\"");
  // Touching the box is not reaching into it.
  EXPECT_NO_THROW(loadCaseFromString(
      water + "[[body]]\nname = \"block\"\nbox = { min = [0.2, 0.12], max = [0.3, 0.16] }\n", "t"));
  // The first box's rows: 116 columns a = 0.5/116 m apart, 32 rows h = 0.12/32 m apart. A
  // 0.3 m box gets 70 columns of 0.3/70 m; no width near it on the lattice lines fits a (only
  // multiples of 116 a do), so the message proposes the first box's size.
  const std::string second = water + "[[fluid]]\nname = \"w2\"\n";
  const std::string wrong =
      loadError(second + "box = { min = [0, 0.14], max = [0.3, 0.16] }\n").what();
  EXPECT_EQ(wrong.rfind("case.toml:17: fluid \"w2\" gets hexagonal rows a = 0.00428571 m apart "
                        "and h = 0.004 m, fluid \"water\" (line 12) a = 0.00431034 m",
                        0),
            0u)
      << wrong;
  EXPECT_NE(wrong.find("give it the first fluid's size (0.5 m by 0.12 m)"), std::string::npos)
      << wrong;
  // Boxes that meet or overlap: their rows would not join into one lattice.
  EXPECT_CASE_ERROR(second + "box = { min = [0.2, 0.12], max = [0.3, 0.16] }\n",
                    "case.toml:17: fluid \"w2\" meets fluid \"water\" (line 12): the hexagonal "
                    "rows fill each box on its own, and the rows of boxes that meet or overlap do "
                    "not join into one lattice; make them one box or keep them apart, or use "
                    "particles.packing = \"square\"");
  // Written and read back.
  const CaseConfig c = loadCaseFromString(water, "t");
  EXPECT_NE(caseToToml(c).find("\npacking = \"hexagonal\"\n"), std::string::npos);
  expectEqualCases(c, loadCaseFromString(caseToToml(c), "as-run.toml"));
}

// [settle] is off by default and then absent from the case as run (so that the cases of earlier
// versions read as the same case); when on, it is written and read back, and its time becomes
// whole steps of time.step.
TEST(CaseLoader, SettleIsWrittenOnlyWhenOnAndCountsWholeSteps) {
  const CaseConfig off = loadCaseFromString(kMinimal, "min.toml");
  EXPECT_EQ(off.settle.time, 0.0);
  EXPECT_EQ(off.settleSteps(), 0);
  EXPECT_EQ(caseToToml(off).find("[settle]"), std::string::npos);

  const CaseConfig on =
      loadCaseFromString(kMinimal, "min.toml", {"settle.time=0.00104", "settle.damping_time=0.3"});
  EXPECT_EQ(on.settle.damping_time, 0.3);
  // At the minimal case's step of 1e-4 s: 10.4 steps are 10, 10.6 are 11.
  EXPECT_EQ(on.settleSteps(), 10);
  EXPECT_EQ(loadCaseFromString(kMinimal, "min.toml", {"settle.time=0.00106"}).settleSteps(), 11);
  const std::string text = caseToToml(on);
  EXPECT_NE(text.find("[settle]\ntime = 0.00104\ndamping_time = 0.3\n"), std::string::npos) << text;
  expectEqualCases(on, loadCaseFromString(text, "as-run.toml"));

  // A settling shorter than half a step still takes one.
  EXPECT_EQ(loadCaseFromString(kMinimal, "min.toml", {"settle.time=1e-12"}).settleSteps(), 1);

  // free_time: the last whole steps undamped, written only when on; unused without settling.
  EXPECT_EQ(on.settleDampedSteps(), 10);
  EXPECT_EQ(text.find("free_time"), std::string::npos);
  const CaseConfig part =
      loadCaseFromString(kMinimal, "min.toml", {"settle.time=0.00104", "settle.free_time=0.00031"});
  EXPECT_EQ(part.settleSteps(), 10);
  EXPECT_EQ(part.settleDampedSteps(), 7);  // 3.1 free steps are 3
  const std::string part_text = caseToToml(part);
  EXPECT_NE(part_text.find("damping_time = 0.2\nfree_time = 0.00031\n"), std::string::npos)
      << part_text;
  expectEqualCases(part, loadCaseFromString(part_text, "as-run.toml"));
  EXPECT_EQ(loadCaseFromString(kMinimal, "min.toml", {"settle.free_time=5"}).settleSteps(), 0);
}

// check's method line: the keys that differ from Method{}, as the case as run writes them,
// in its order; none for the defaults.
TEST(CaseLoader, MethodChangesListTheKeysOffTheirDefaults) {
  EXPECT_TRUE(methodChanges(Method{}).empty());
  EXPECT_TRUE(methodChanges(loadCaseFromString(kMinimal, "min.toml").method).empty());
  const CaseConfig c = loadCaseFromString(
      kMinimal, "min.toml", {"method.pressure_gradient=min", "method.surface_band=0.015"});
  EXPECT_EQ(methodChanges(c.method),
            (std::vector<std::string>{"pressure_gradient = \"min\"", "surface_band = 0.015"}));
}

// method.surface_band, like [settle], is written into the run's case.toml only when on (an
// earlier run folder reads as the same case), and reads back as written.
TEST(CaseLoader, SurfaceBandIsWrittenOnlyWhenOn) {
  const CaseConfig off = loadCaseFromString(kMinimal, "min.toml");
  EXPECT_EQ(off.method.surface_band, 0.0);
  EXPECT_EQ(caseToToml(off).find("surface_band"), std::string::npos);
  const CaseConfig on = loadCaseFromString(kMinimal, "min.toml", {"method.surface_band=0.015"});
  const std::string text = caseToToml(on);
  EXPECT_NE(text.find("\nsurface_band = 0.015\n"), std::string::npos) << text;
  expectEqualCases(on, loadCaseFromString(text, "as-run.toml"));
}

TEST(CaseLoader, PpeLaplacianIsWrittenOnlyWhenNotTheStandard) {
  const CaseConfig off = loadCaseFromString(kMinimal, "min.toml");
  EXPECT_EQ(off.method.ppe_laplacian, PpeLaplacian::standard);
  EXPECT_EQ(caseToToml(off).find("ppe_laplacian"), std::string::npos);
  const CaseConfig on =
      loadCaseFromString(kMinimal, "min.toml", {"method.ppe_laplacian=\"higher-order\""});
  const std::string text = caseToToml(on);
  EXPECT_NE(text.find("\nppe_laplacian = \"higher-order\"\n"), std::string::npos) << text;
  expectEqualCases(on, loadCaseFromString(text, "as-run.toml"));
  try {
    loadCaseFromString(kMinimal, "min.toml", {"method.ppe_laplacian=\"hl\""});
    FAIL() << "expected a CaseError";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("\"standard\", \"higher-order\""), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace greenmps
