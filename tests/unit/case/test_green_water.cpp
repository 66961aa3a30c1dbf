// The [green_water] case type (case/green_water.hpp): its expansion, C4's counts against Table 3,
// every protection built on the lattice, the probes, and geometry the resolution cannot hold.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "case/case_loader.hpp"
#include "case/case_writer.hpp"
#include "case/geometry.hpp"
#include "mps/neighbors.hpp"

namespace greenmps {
namespace {

/// A green-water case (8 lines before `extra`): h0, resolution and optional extra text.
std::string gwCase(double h0, int resolution, const std::string& extra = "") {
  return "[case]\n"
         "name = \"gw\"\n"
         "[time]\n"
         "step = 2e-4\n"
         "end = 2.0\n"
         "[green_water]\n"
         "h0 = " +
         std::to_string(h0) +
         "\n"
         "resolution = " +
         std::to_string(resolution) + "\n" + extra;
}

std::string protection(const std::string& type, const std::string& orientation, double length) {
  return "[green_water.protection]\n"
         "type = \"" +
         type + "\"\norientation = \"" + orientation + "\"\nlength = " + std::to_string(length) +
         "\n";
}

const Body& bodyNamed(const CaseConfig& c, const std::string& name, int* index = nullptr) {
  for (std::size_t b = 0; b < c.bodies.size(); ++b)
    if (c.bodies[b].name == name) {
      if (index) *index = static_cast<int>(b);
      return c.bodies[b];
    }
  throw std::runtime_error("no body " + name);
}

TEST(GreenWater, C4CountsMatchPaperTable3) {
  // Every resolution of the paper's Table 3 (docs/case-format.md has the counts by kind).
  const std::pair<int, double> paper[] = {
      {16, 3449.0}, {32, 12259.0}, {64, 45873.0}, {128, 177461.0}, {256, 697489.0}};
  for (const auto& [resolution, expected] : paper) {
    const CaseConfig c = loadCaseFromString(gwCase(0.300, resolution), "c4.toml");
    EXPECT_DOUBLE_EQ(c.particles.spacing, 0.120 / resolution);
    const Particles<2> p = buildParticles<2>(c);
    std::printf("C4 none h1/l0 = %d: total=%zu fluid=%zu wall=%zu dummy=%zu (paper %.0f)\n",
                resolution, p.size(), p.count(Kind::fluid), p.count(Kind::wall),
                p.count(Kind::dummy), expected);
    EXPECT_NEAR(static_cast<double>(p.size()), expected, 0.03 * expected) << resolution;
  }
}

TEST(GreenWater, ExpandsIntoFluidsBodiesAndProbes) {
  const CaseConfig c = loadCaseFromString(gwCase(0.171, 32), "c1.toml");
  ASSERT_EQ(c.fluids.size(), 2u);
  EXPECT_EQ(c.fluids[0].name, "reservoir");
  EXPECT_DOUBLE_EQ(c.fluids[0].shape.max[0], 0.30);
  EXPECT_DOUBLE_EQ(c.fluids[0].shape.max[1], 0.171);
  EXPECT_EQ(c.fluids[1].name, "downstream");
  EXPECT_DOUBLE_EQ(c.fluids[1].shape.min[0], 0.30);
  EXPECT_DOUBLE_EQ(c.fluids[1].shape.max[0], 0.80);
  EXPECT_DOUBLE_EQ(c.fluids[1].shape.max[1], 0.120);
  ASSERT_EQ(c.bodies.size(), 3u);  // no protection
  EXPECT_EQ(c.bodies[0].name, "tank");
  EXPECT_EQ(c.bodies[0].shapes[0].kind, "tank");
  EXPECT_EQ(c.bodies[1].name, "structure");
  EXPECT_DOUBLE_EQ(c.bodies[1].shapes[0].max[1], 0.150);
  EXPECT_EQ(c.bodies[2].name, "a0");
  EXPECT_DOUBLE_EQ(c.bodies[2].shapes[0].min[0], 0.98);
  EXPECT_DOUBLE_EQ(c.bodies[2].shapes[0].max[1], 0.30);

  const std::vector<std::string> names = {"wall_a0", "deck_b0", "pressure_c0", "wave_wp0",
                                          "volume_r0"};
  ASSERT_EQ(c.probes.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) EXPECT_EQ(c.probes[i].name, names[i]);
  EXPECT_EQ(c.probes[0].type, "force");
  EXPECT_EQ(c.probes[0].body, "a0");
  EXPECT_FALSE(c.probes[0].has_region);
  EXPECT_EQ(c.probes[1].body, "structure");
  EXPECT_TRUE(c.probes[1].has_region);
  EXPECT_DOUBLE_EQ(c.probes[1].region_min[0], 0.80);
  EXPECT_DOUBLE_EQ(c.probes[1].region_max[0], 0.98);
  EXPECT_DOUBLE_EQ(c.probes[1].region_min[1], 0.14);
  EXPECT_DOUBLE_EQ(c.probes[1].region_max[1], 0.16);
  EXPECT_EQ(c.probes[2].type, "pressure");
  EXPECT_EQ(c.probes[2].from, "wall");
  EXPECT_DOUBLE_EQ(c.probes[2].point[0], 0.98);
  EXPECT_DOUBLE_EQ(c.probes[2].point[1], 0.16);
  EXPECT_EQ(c.probes[3].type, "elevation");
  EXPECT_DOUBLE_EQ(c.probes[3].x, 0.70);
  EXPECT_EQ(c.probes[4].type, "volume");
  EXPECT_DOUBLE_EQ(c.probes[4].region_min[0], 0.80);
  EXPECT_DOUBLE_EQ(c.probes[4].region_max[0], 0.98);
  EXPECT_DOUBLE_EQ(c.probes[4].region_min[1], 0.15);
  EXPECT_DOUBLE_EQ(c.probes[4].region_max[1], 0.45);

  // With a protection: its body and its force probe, right after wall_a0.
  const CaseConfig s =
      loadCaseFromString(gwCase(0.171, 32, protection("solid", "vertical", 0.04)), "c1.toml");
  ASSERT_EQ(s.bodies.size(), 4u);
  EXPECT_EQ(s.bodies[3].name, "protection");
  ASSERT_EQ(s.probes.size(), 6u);
  EXPECT_EQ(s.probes[1].name, "protection");
  EXPECT_EQ(s.probes[1].body, "protection");
}

TEST(GreenWater, UserProbesAndBodiesAreKept) {
  const CaseConfig c = loadCaseFromString(gwCase(0.3, 16,
                                                 "[[probe]]\nname = \"extra\"\ntype = \"force\"\n"
                                                 "body = \"a0\"\n"
                                                 "[[body]]\nname = \"rock\"\n"
                                                 "box = { min = [0.5, 0], max = [0.52, 0.02] }\n"),
                                          "c.toml");
  EXPECT_EQ(c.probes.size(), 6u);
  EXPECT_EQ(c.probes.back().name, "extra");
  EXPECT_EQ(c.bodies.back().name, "rock");
  // A name the expansion uses is a clash, reported at the file's element.
  try {
    loadCaseFromString(gwCase(0.3, 16,
                              "[[body]]\nname = \"a0\"\nbox = { min = [0.5, 0], max = "
                              "[0.52, 0.02] }\n"),
                       "c.toml");
    FAIL() << "loaded";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 10);
    EXPECT_NE(e.message().find("\"a0\" is used twice (first at line 6)"), std::string::npos)
        << e.what();
  }
}

// The hexagonal rows fill boxes apart from bodies and from each other: a green-water case's
// fluids are neither, and the case refuses the packing at its line.
TEST(GreenWater, RefusesTheHexagonalPacking) {
  try {
    loadCaseFromString(gwCase(0.3, 16, "[particles]\npacking = \"hexagonal\"\n"), "c.toml");
    FAIL() << "loaded";
  } catch (const CaseError& e) {
    EXPECT_STREQ(e.what(),
                 "c.toml:10: particles.packing = \"hexagonal\" is for still water in a box; a "
                 "[green_water] case's fluids meet the structure and each other, and it is built "
                 "on the square lattice: use \"square\"");
  }
}

TEST(GreenWater, OverridesReachTheGeneratedElementsByName) {
  // The probes, bodies and fluids [green_water] generates are not in the file: an override
  // that names one is applied once the table is expanded, and checked as the file's are.
  const CaseConfig c = loadCaseFromString(
      gwCase(0.3, 16), "c.toml",
      {"probe.pressure_c0.radius=3", "probe.pressure_c0.from=all",
       "fluid.reservoir.velocity=[0.1, 0]", "probe.wave_wp0.name=wp0", "probe.wp0.width=2"});
  std::size_t found = 0;
  for (const ProbeConfig& p : c.probes) {
    if (p.name == "pressure_c0") {
      EXPECT_EQ(p.radius, 3.0);
      EXPECT_EQ(p.from, "all");
      ++found;
    }
    if (p.name == "wp0") {
      EXPECT_EQ(p.width, 2.0);
      ++found;
    }
  }
  EXPECT_EQ(found, 2u);
  EXPECT_EQ(c.fluids.front().name, "reservoir");
  EXPECT_EQ(c.fluids.front().velocity, (Point2{0.1, 0.0}));
  // The case as run holds the overridden element, so a resume sees the same case.
  const CaseConfig again = loadCaseFromString(caseToToml(c), "case.toml");
  EXPECT_EQ(caseToToml(again), caseToToml(c));
  // Without overrides the generated elements read back unchanged.
  const CaseConfig plain = loadCaseFromString(gwCase(0.3, 16), "c.toml");
  EXPECT_EQ(plain.probes.size(), 5u);
  EXPECT_EQ(plain.probes[2].radius, 2.1);

  auto what = [](const std::string& override_text) {
    try {
      loadCaseFromString(gwCase(0.3, 16), "c.toml", {override_text});
    } catch (const CaseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(what("probe.pressure_c0.radius=-1"),
            "--set probe.pressure_c0.radius=-1:0: probe.pressure_c0.radius = -1 must be > 0");
  EXPECT_EQ(what("probe.c0.radius=2"),
            "--set probe.c0.radius=2:0: cannot set probe.c0.radius: there is no probe named "
            "\"c0\" (probes: \"wall_a0\", \"deck_b0\", \"pressure_c0\", \"wave_wp0\", "
            "\"volume_r0\")");
  EXPECT_EQ(what("probe.wall_a0.body=zz"),
            "--set probe.wall_a0.body=zz:0: probe \"wall_a0\": there is no [[body]] named "
            "\"zz\" (bodies: \"tank\", \"structure\", \"a0\")");
  EXPECT_EQ(what("fluid.reservoir.box={min=[0,0],max=[3,0.3]}"),
            "--set fluid.reservoir.box={min=[0,0],max=[3,0.3]}:0: fluid \"reservoir\" extends "
            "outside the tank \"tank\" (x 0.00..3.00 vs 0.00..1.00)");
  // An override of the element itself, not of one of its keys, is an error (it was read as
  // a table before the check, found in review).
  EXPECT_EQ(what("probe.pressure_c0=3"),
            "--set probe.pressure_c0=3:0: probe elements must be tables, got integer");
  // A clash made by a rename is reported at the override, the first use at [green_water].
  EXPECT_EQ(what("probe.wave_wp0.name=wall_a0"),
            "--set probe.wave_wp0.name=wall_a0:0: probe name \"wall_a0\" is used twice (first at "
            "line 6)");
}

struct ProtectionCase {
  std::string type;
  std::string orientation;
};

TEST(GreenWater, EveryProtectionBuildsWithBothFacesWetted) {
  const ProtectionCase cases[] = {{"solid", "vertical"},
                                  {"solid", "horizontal"},
                                  {"grating", "vertical"},
                                  {"grating", "horizontal"}};
  for (const auto& pc : cases) {
    SCOPED_TRACE(pc.type + " " + pc.orientation);
    const int resolution = pc.type == "grating" ? 85 : 64;
    const CaseConfig c = loadCaseFromString(
        gwCase(0.171, resolution, protection(pc.type, pc.orientation, 0.075)), "c.toml");
    const double l0 = c.particles.spacing;
    int protection_index = -1;
    const Body& body = bodyNamed(c, "protection", &protection_index);
    ASSERT_EQ(protection_index, 3);
    const Particles<2> p = buildParticles<2>(c);

    // Body ids: fluid −1, solid particles in the four bodies; every body present.
    std::vector<std::size_t> per_body(c.bodies.size(), 0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.kind[i] == Kind::fluid) {
        EXPECT_EQ(p.body[i], -1);
        continue;
      }
      ASSERT_GE(p.body[i], 0);
      ASSERT_LT(p.body[i], static_cast<int>(c.bodies.size()));
      ++per_body[static_cast<std::size_t>(p.body[i])];
      // Each solid particle lies inside a shape of its own body.
      bool inside = false;
      for (const auto& s : c.bodies[static_cast<std::size_t>(p.body[i])].shapes)
        inside = inside ||
                 shapeContains(s, p.position[i][0], p.position[i][1], l0, c.particles.wall_layers);
      EXPECT_TRUE(inside) << i;
    }
    for (std::size_t b = 0; b < per_body.size(); ++b) EXPECT_GT(per_body[b], 0u) << b;

    // No two particles closer than 0.999 l0.
    NeighborList<2> nl(0.999 * l0, 0.0);
    nl.build(p);
    EXPECT_EQ(nl.entries(), 0u);

    // Both faces wetted: for the plate (or for each full slat), wall particles of the
    // protection whose face areas point to either side along the plate's (slat's) normal.
    const bool vertical = pc.orientation == "vertical";
    std::vector<std::pair<const Shape*, Vec<2>>> pieces;  // shape, its normal
    if (pc.type == "solid") {
      ASSERT_EQ(body.shapes.size(), 1u);
      pieces.emplace_back(&body.shapes[0], vertical ? Vec<2>(1, 0) : Vec<2>(0, 1));
      // 6 mm = 3.2 l0: wall on both faces, dummy between.
      std::size_t dummies = 0;
      for (std::size_t i = 0; i < p.size(); ++i)
        dummies += p.body[i] == protection_index && p.kind[i] == Kind::dummy;
      EXPECT_GT(dummies, 0u);
    } else {
      const double a = 45.0 * std::numbers::pi / 180.0;
      const Vec<2> axis = vertical ? Vec<2>(0, 1) : Vec<2>(-1, 0);
      const Vec<2> d(axis[0] * std::cos(a) - axis[1] * std::sin(a),
                     axis[0] * std::sin(a) + axis[1] * std::cos(a));
      double max_area = 0.0;
      auto area = [](const Shape& s) {
        double twice = 0.0;
        for (std::size_t k = 0; k < s.points.size(); ++k) {
          const auto& u = s.points[k];
          const auto& v = s.points[(k + 1) % s.points.size()];
          twice += u[0] * v[1] - v[0] * u[1];
        }
        return 0.5 * std::abs(twice);
      };
      for (const auto& s : body.shapes) max_area = std::max(max_area, area(s));
      for (const auto& s : body.shapes) {
        EXPECT_EQ(s.kind, "polygon");
        if (area(s) > 0.9 * max_area) pieces.emplace_back(&s, Vec<2>(-d[1], d[0]));
      }
      // lb = 75 mm along the axis, slats 6 mm apart normally (8.5 mm along the axis).
      EXPECT_GE(pieces.size(), 7u);
    }
    for (const auto& [shape, normal] : pieces) {
      bool plus = false, minus = false;
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.body[i] != protection_index || p.kind[i] != Kind::wall) continue;
        if (!shapeContains(*shape, p.position[i][0], p.position[i][1], l0, 3)) continue;
        const double an = p.area[i].dot(normal);
        plus = plus || an > 0.0;
        minus = minus || an < 0.0;
      }
      EXPECT_TRUE(plus && minus);
    }
  }
}

// The sign of the slope of a slat polygon's long axis: the covariance of its vertices.
double slatSlopeSign(const Shape& slat) {
  double mx = 0.0, my = 0.0;
  for (const auto& p : slat.points) mx += p[0], my += p[1];
  mx /= static_cast<double>(slat.points.size());
  my /= static_cast<double>(slat.points.size());
  double cxy = 0.0;
  for (const auto& p : slat.points) cxy += (p[0] - mx) * (p[1] - my);
  return cxy > 0.0 ? 1.0 : -1.0;
}

TEST(GreenWater, SlatsRiseTowardsTheSeaByDefaultInBothOrientations) {
  // kSlatAngleHorizontal = 135 and kSlatAngleVertical = 45 (the paper's 45° slats, their sense
  // an assumption: docs/case-format.md). The sea is at -x: a slat rising towards it has
  // dy/dx < 0. slat_angle = 45 on a horizontal grating is the mirror image, rising towards
  // the deck.
  for (const char* orientation : {"horizontal", "vertical"}) {
    const CaseConfig c =
        loadCaseFromString(gwCase(0.171, 85, protection("grating", orientation, 0.04)), "c.toml");
    const double expected = std::string(orientation) == "horizontal" ? 135.0 : 45.0;
    EXPECT_EQ(c.green_water->protection.slat_angle, expected) << orientation;
    const Body& grating = bodyNamed(c, "protection");
    ASSERT_GE(grating.shapes.size(), 4u) << orientation;
    for (const Shape& slat : grating.shapes) EXPECT_EQ(slatSlopeSign(slat), -1.0) << orientation;
  }
  const CaseConfig mirrored = loadCaseFromString(
      gwCase(0.171, 85, protection("grating", "horizontal", 0.04) + "slat_angle = 45\n"), "c.toml");
  for (const Shape& slat : bodyNamed(mirrored, "protection").shapes)
    EXPECT_EQ(slatSlopeSign(slat), 1.0);
}

TEST(GreenWater, RefusesAnUnresolvableGrating) {
  const std::string text = gwCase(0.3, 32, protection("grating", "vertical", 0.04));
  try {
    loadCaseFromString(text, "case.toml");
    FAIL() << "loaded";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 9);  // [green_water.protection]
    EXPECT_EQ(e.message(),
              "grating slat gap 4.0 mm is 1.1 l0 at l0 = 3.75 mm; at least 2 l0 is needed "
              "(spacing <= 1.41 mm, i.e. resolution >= 85)");
  }
  // At h1/l0 = 60 the gap is 2 l0, but a 45° slat of 2 mm = 1 l0 may be a single diagonal
  // chain of nodes: sqrt(2) l0 is needed.
  try {
    loadCaseFromString(gwCase(0.3, 60, protection("grating", "vertical", 0.04)), "case.toml");
    FAIL() << "loaded";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 9);
    EXPECT_EQ(e.message(),
              "grating slat thickness 2.0 mm is 1.0 l0 at l0 = 2.0 mm; at least 1.41 l0 is "
              "needed (spacing <= 1.41 mm, i.e. resolution >= 85)");
  }
  // The smallest accepted resolution.
  EXPECT_NO_THROW(
      loadCaseFromString(gwCase(0.3, 85, protection("grating", "vertical", 0.04)), "c.toml"));
  EXPECT_THROW(
      loadCaseFromString(gwCase(0.3, 84, protection("grating", "vertical", 0.04)), "c.toml"),
      CaseError);
  // The same refusal when the resolution comes from --set.
  EXPECT_THROW(loadCaseFromString(gwCase(0.3, 85, protection("grating", "horizontal", 0.04)),
                                  "c.toml", {"green_water.resolution=40"}),
               CaseError);
  // A solid plate thinner than l0 would hold no lattice node.
  try {
    loadCaseFromString(gwCase(0.3, 16, protection("solid", "horizontal", 0.04)), "case.toml");
    FAIL() << "loaded";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 9);
    EXPECT_EQ(e.message(),
              "solid protection thickness 6.0 mm is 0.8 l0 at l0 = 7.5 mm; at least 1 l0 is "
              "needed (spacing <= 6.0 mm, i.e. resolution >= 20)");
  }
}

TEST(GreenWater, TheDeckIsBuiltOnTheNearestLatticeLine) {
  // Particles sit on the nodes (j + 1/2) l0 and the structure holds the nodes below
  // deck_height, so its wetted top row ends at the lattice line l0 * ceil(deck/l0 - 1/2):
  // deck_height rounded to a multiple of l0. Worked by hand (l0 = h1 / resolution):
  // 16 (7.5 mm): 0.125 -> 17 l0 = 0.1275, 0.130 -> 17 l0 as well (one geometry), 0.150 ->
  // 20 l0; 32 (3.75 mm): 0.125 -> 33 l0 = 0.12375, 0.130 -> 35 l0 = 0.13125; 64: 0.125 ->
  // 67 l0 = 0.125625. `greenmps facts` gives the report this deck.
  const struct {
    int resolution;
    double deck, surface;
  } cases[] = {{16, 0.125, 0.1275},  {16, 0.130, 0.1275},  {16, 0.150, 0.150},
               {32, 0.125, 0.12375}, {32, 0.130, 0.13125}, {64, 0.125, 0.125625}};
  for (const auto& k : cases) {
    const CaseConfig c = loadCaseFromString(
        gwCase(0.3, k.resolution, "deck_height = " + std::to_string(k.deck) + "\n"), "c.toml");
    int structure = -1;
    bodyNamed(c, "structure", &structure);
    const Particles<2> p = buildParticles<2>(c);
    double top = -1.0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.body[i] == structure && p.kind[i] == Kind::wall) top = std::max(top, p.position[i][1]);
    const double l0 = c.particles.spacing;
    EXPECT_NEAR(top + 0.5 * l0, k.surface, 1e-12) << k.resolution << " " << k.deck;
    EXPECT_NEAR(builtBounds(p, structure, l0).max[1], k.surface, 1e-12);  // `check` prints it
  }
}

/// The lattice bounds of a body as built, against the faces expected (to rounding).
void expectBuilt(const BuiltBounds<2>& b, const std::array<double, 2>& lo,
                 const std::array<double, 2>& hi) {
  for (int d = 0; d < 2; ++d) {
    EXPECT_NEAR(b.min[d], lo[d], 1e-12) << "min " << d;
    EXPECT_NEAR(b.max[d], hi[d], 1e-12) << "max " << d;
  }
}

TEST(GreenWater, TheProtectionIsBuiltFaceByFaceOnTheLattice) {
  // The solid horizontal plate [0.76, 0.80] x [0.144, 0.150] at h1/l0 = 32 (l0 = 3.75 mm):
  // its left face 0.76 = 202.67 l0 goes to 203 l0 = 0.76125, the structure's front face
  // 0.80 = 213.33 l0 to 213 l0 = 0.79875 (so lb as built is 10 l0 = 0.0375 m), its bottom
  // 0.144 = 38.4 l0 to 38 l0 = 0.1425 and its top, the deck, 0.150 = 40 l0 stays (tb as
  // built 2 l0 = 7.5 mm). What `greenmps check` prints as "protection: built lb = ...".
  const CaseConfig c =
      loadCaseFromString(gwCase(0.3, 32, protection("solid", "horizontal", 0.040)), "c.toml");
  int plate = -1, structure = -1;
  bodyNamed(c, "protection", &plate);
  bodyNamed(c, "structure", &structure);
  const Particles<2> p = buildParticles<2>(c);
  const double l0 = c.particles.spacing;
  expectBuilt(builtBounds(p, plate, l0), {0.76125, 0.1425}, {0.79875, 0.150});
  EXPECT_NEAR(builtBounds(p, structure, l0).min[0], 0.79875, 1e-12);
  // What `check` prints and provenance.json records: lb = 0.79875 - 0.76125, tb = 2 l0.
  const GreenWaterAsBuilt built = greenWaterAsBuilt(c, p);
  EXPECT_NEAR(built.deck_height, 0.150, 1e-12);
  EXPECT_NEAR(built.protection_length, 0.0375, 1e-12);
  EXPECT_NEAR(built.protection_thickness, 0.0075, 1e-12);
  // The vertical 75 mm plate [0.80, 0.806] x [0.150, 0.225]: its faces 0.80 -> 213 l0 and
  // 0.806 = 214.93 l0 -> 215 l0 (tb 2 l0 = 7.5 mm), its top 0.225 = 60 l0 stays (lb 20 l0).
  const CaseConfig v =
      loadCaseFromString(gwCase(0.3, 32, protection("solid", "vertical", 0.075)), "c.toml");
  const GreenWaterAsBuilt up = greenWaterAsBuilt(v, buildParticles<2>(v));
  EXPECT_NEAR(up.protection_length, 0.075, 1e-12);
  EXPECT_NEAR(up.protection_thickness, 0.0075, 1e-12);
  // Without a protection only the deck is known.
  const CaseConfig none = loadCaseFromString(gwCase(0.3, 32, ""), "c.toml");
  const GreenWaterAsBuilt bare = greenWaterAsBuilt(none, buildParticles<2>(none));
  EXPECT_NEAR(bare.deck_height, 0.150, 1e-12);
  EXPECT_TRUE(std::isnan(bare.protection_length));
}

TEST(GreenWater, AHorizontalProtectionAboveTheDeckLevelIsALip) {
  // level = "above": the 40 mm plate's bottom face at deck level, [0.76, 0.80] x [0.150,
  // 0.156] at h1/l0 = 32: its top 0.156 = 41.6 l0 goes to 42 l0 = 0.1575 (tb as built 2 l0,
  // as below the deck), its bottom, the deck line 40 l0, stays; x as for the default plate.
  const CaseConfig c = loadCaseFromString(
      gwCase(0.3, 32, protection("solid", "horizontal", 0.040) + "level = \"above\"\n"), "c.toml");
  ASSERT_TRUE(c.green_water);
  EXPECT_EQ(c.green_water->protection.level, "above");
  int plate = -1;
  bodyNamed(c, "protection", &plate);
  const Particles<2> p = buildParticles<2>(c);
  const double l0 = c.particles.spacing;
  expectBuilt(builtBounds(p, plate, l0), {0.76125, 0.150}, {0.79875, 0.1575});
  const GreenWaterAsBuilt built = greenWaterAsBuilt(c, p);
  EXPECT_NEAR(built.protection_length, 0.0375, 1e-12);
  EXPECT_NEAR(built.protection_thickness, 0.0075, 1e-12);
  // Both faces wetted (wall particles facing up and down), no particle closer than 0.999 l0.
  bool up = false, down = false;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.body[i] != plate || p.kind[i] != Kind::wall) continue;
    up = up || p.area[i][1] > 0.0;
    down = down || p.area[i][1] < 0.0;
  }
  EXPECT_TRUE(up && down);
  NeighborList<2> nl(0.999 * l0, 0.0);
  nl.build(p);
  EXPECT_EQ(nl.entries(), 0u);
  // "below" is the default and the paper's reading (top face flush with the deck).
  const CaseConfig below =
      loadCaseFromString(gwCase(0.3, 32, protection("solid", "horizontal", 0.040)), "c.toml");
  EXPECT_EQ(below.green_water->protection.level, "below");
  // A vertical protection has no level: refused at the key's line (9 + 4: type, orientation,
  // length, then level).
  try {
    loadCaseFromString(
        gwCase(0.3, 32, protection("solid", "vertical", 0.040) + "level = \"above\"\n"), "c.toml");
    FAIL() << "level on a vertical protection was accepted";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("c.toml:13: green_water.protection.level places a "
                                         "horizontal protection"),
              std::string::npos)
        << e.what();
  }
}

TEST(GreenWater, ResolutionAndSpacing) {
  // Both given and equal: fine; different: refused at particles.spacing.
  const std::string same = gwCase(0.3, 32, "[particles]\nspacing = 0.00375\n");
  EXPECT_NO_THROW(loadCaseFromString(same, "c.toml"));
  try {
    loadCaseFromString(gwCase(0.3, 32, "[particles]\nspacing = 0.004\n"), "case.toml");
    FAIL() << "loaded";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 10);
    EXPECT_NE(e.message().find("contradicts green_water.resolution = 32"), std::string::npos)
        << e.what();
  }
  // Neither given: particles.spacing is required as for any case.
  EXPECT_THROW(loadCaseFromString("[case]\nname = \"gw\"\n[time]\nstep = 2e-4\nend = 2.0\n"
                                  "[green_water]\nh0 = 0.3\n",
                                  "c.toml"),
               CaseError);
  // A key of another protection type is refused with a hint.
  try {
    loadCaseFromString(gwCase(0.3, 32, protection("solid", "vertical", 0.04) + "slat_angle = 30\n"),
                       "case.toml");
    FAIL() << "loaded";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.line(), 13);
    EXPECT_NE(e.message().find("used by type \"grating\""), std::string::npos) << e.what();
  }
}

TEST(GreenWater, CaseAsRunIsTheExpandedCase) {
  const CaseConfig c =
      loadCaseFromString(gwCase(0.3, 85, protection("grating", "horizontal", 0.075)), "c.toml");
  const std::string text = caseToToml(c);
  EXPECT_EQ(text.find("green_water"), std::string::npos);
  const CaseConfig again = loadCaseFromString(text, "case.toml");
  EXPECT_EQ(again.fluids.size(), c.fluids.size());
  EXPECT_EQ(again.bodies.size(), c.bodies.size());
  EXPECT_EQ(again.probes.size(), c.probes.size());
  EXPECT_EQ(caseToToml(again), text);
  EXPECT_EQ(buildParticles<2>(again).size(), buildParticles<2>(c).size());
}

}  // namespace
}  // namespace greenmps
