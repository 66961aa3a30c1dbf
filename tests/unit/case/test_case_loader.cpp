// The case loader (case/case_loader.hpp): values and defaults, and every error class with its
// exact FILE:LINE (syntax, unknown keys, types, ranges, choices, missing keys, shapes, probes).
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "../case_texts.hpp"
#include "case/case_loader.hpp"

namespace greenmps {
namespace {

using test::doc;
using test::kMinimal;
using test::kRich;
using test::loadError;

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
                    "\"difference\", \"min\", \"sum\", \"corrected\", \"corrected-min\"");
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

}  // namespace
}  // namespace greenmps
