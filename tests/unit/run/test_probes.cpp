// The probes (run/probes.hpp) on hand-checkable configurations: force, pressure, volume,
// elevation and front, per unit width and over a width, and the probes refused before a run.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "../test_helpers.hpp"
#include "case/case_error.hpp"
#include "case/geometry.hpp"
#include "run/probes.hpp"

using namespace greenmps;

namespace {
CaseConfig probeCase() {
  auto c = test::tankCase(0.1, 0.04, 0.06, 0.005);
  return c;
}
ProbeConfig probe(const std::string& type) {
  ProbeConfig pc;
  pc.name = type;
  pc.type = type;
  return pc;
}
/// The force on the probe case's right tank wall (x > 0.1 m: the wall's particles only).
ProbeConfig rightWallForce() {
  ProbeConfig pc = probe("force");
  pc.body = "tank";
  pc.has_region = true;
  pc.region_min = {0.1, -1.0};
  pc.region_max = {1.0, 1.0};
  return pc;
}
/// The fluid volume in the left half of the probe case's water, x in [0, 0.05] m.
ProbeConfig leftHalfVolume() {
  ProbeConfig v = probe("volume");
  v.has_region = true;
  v.region_min = {0.0, 0.0};
  v.region_max = {0.05, 1.0};
  return v;
}
/// The probe case's particles with a uniform 100 Pa on every wall particle.
Particles<2> wallsAt100Pa(const CaseConfig& c) {
  Particles<2> p = buildParticles<2>(c);
  for (std::size_t i = 0; i < p.size(); ++i) p.pressure[i] = p.kind[i] == Kind::wall ? 100 : 0;
  return p;
}
}  // namespace

TEST(Probes, ForceIsPressureTimesFaceArea) {
  const auto c = probeCase();
  // Uniform pressure 100 Pa on every wall particle: the right wall (area −x, 0.06 m) is
  // pushed by +6 N/m in x; restricted to x > 0.1 only that wall counts.
  const Particles<2> p = wallsAt100Pa(c);
  const auto f = createProbe<2>(rightWallForce(), c)->sample(p);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_NEAR(f[0], 100 * 0.06, 1e-9);  // 6 N/m
  EXPECT_NEAR(f[1], 0.0, 1e-12);        // no vertical face on the right wall
  EXPECT_NEAR(f[2], std::hypot(f[0], f[1]), 1e-12);
}

TEST(Probes, PressureIsShepardAverageOfChosenKinds) {
  const auto c = probeCase();
  Particles<2> p = buildParticles<2>(c);
  for (std::size_t i = 0; i < p.size(); ++i)
    p.pressure[i] = p.kind[i] == Kind::fluid ? 1000.0 * (0.04 - p.position[i][1]) : 7.0;
  ProbeConfig pc = probe("pressure");
  pc.point = {0.05, 0.02};  // a lattice node corner: symmetric neighbourhood
  pc.from = "fluid";
  // Linear field, symmetric weights about the point → exact value 1000 (0.04 − 0.02).
  EXPECT_NEAR(createProbe<2>(pc, c)->sample(p)[0], 20.0, 1e-9);
  pc.from = "wall";
  pc.point = {-0.0025, 0.03};
  EXPECT_NEAR(createProbe<2>(pc, c)->sample(p)[0], 7.0, 1e-12);
}

TEST(Probes, VolumeElevationAndFront) {
  const auto c = probeCase();
  const Particles<2> p = buildParticles<2>(c);
  EXPECT_NEAR(createProbe<2>(leftHalfVolume(), c)->sample(p)[0], 0.05 * 0.04, 1e-12);
  ProbeConfig e = probe("elevation");
  e.x = 0.03;
  EXPECT_NEAR(createProbe<2>(e, c)->sample(p)[0], 0.04, 1e-12);
  ProbeConfig fr = probe("front");
  EXPECT_NEAR(createProbe<2>(fr, c)->sample(p)[0], 0.1, 1e-12);
}

// The wave gauge reads the water column, not the spray (probe.measure, docs/case-format.md).
// The probe case's still water is 0.04 m deep on l0 = 5 mm (rows at 2.5 ... 37.5 mm); a
// droplet added 5 l0 above its surface, centre at 0.04 + 4.5 l0 = 0.0625 m, is read by
// "highest" (0.0625 + l0/2 = 0.065 m) and not by "column" (0.04 m). A particle 1.5 l0 above
// the top row (within the column's gap of 2 l0) belongs to the column; without the water a
// droplet over the dry floor reads 0.
TEST(Probes, TheColumnGaugeReadsTheWaterNotTheSpray) {
  const auto c = probeCase();
  Particles<2> p = buildParticles<2>(c);
  ProbeConfig column = probe("elevation");
  column.x = 0.03;
  ProbeConfig highest = column;
  highest.measure = "highest";
  EXPECT_NEAR(createProbe<2>(column, c)->sample(p)[0], 0.04, 1e-12);
  EXPECT_NEAR(createProbe<2>(highest, c)->sample(p)[0], 0.04, 1e-12);

  Particles<2> spray = p;
  spray.add(Vec<2>(0.0325, 0.0625), Kind::fluid, -1);
  EXPECT_NEAR(createProbe<2>(column, c)->sample(spray)[0], 0.04, 1e-12);
  EXPECT_NEAR(createProbe<2>(highest, c)->sample(spray)[0], 0.065, 1e-12);

  Particles<2> crest = p;  // 7.5 mm above the top row's 37.5 mm: one column
  crest.add(Vec<2>(0.0325, 0.045), Kind::fluid, -1);
  EXPECT_NEAR(createProbe<2>(column, c)->sample(crest)[0], 0.0475, 1e-12);

  Particles<2> dry;  // the tank's floor under the gauge and one droplet 30 mm above it
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind[i] != Kind::fluid) dry.add(p.position[i], p.kind[i], p.body[i]);
  dry.add(Vec<2>(0.0325, 0.0325), Kind::fluid, -1);
  EXPECT_EQ(createProbe<2>(column, c)->sample(dry)[0], 0.0);
  EXPECT_NEAR(createProbe<2>(highest, c)->sample(dry)[0], 0.035, 1e-12);
}

// A particle of the hexagonal rows stands for a h of fluid: the whole box's volume is W H less
// the one particle each odd row lacks (16 a h, 0.43 % of it).
TEST(Probes, VolumeCountsTheHexagonalRowsParticleArea) {
  auto c = test::tankCase(0.5, 0.12, 0.2, 0.004);
  c.particles.packing = "hexagonal";
  const Particles<2> p = buildParticles<2>(c);
  ProbeConfig v = probe("volume");
  v.has_region = true;
  v.region_min = {0.0, 0.0};
  v.region_max = {0.5, 0.12};
  const double a = 0.5 / 116, h = 0.12 / 32;
  EXPECT_NEAR(createProbe<2>(v, c)->sample(p)[0], 0.5 * 0.12 - 16 * a * h, 1e-12);
}

TEST(Probes, AWidthAddsTheLoadsOverItBesideThePerUnitWidthColumns) {
  // output.width = b: the force and volume probes keep their per-unit-width columns, value for
  // value, and add the same loads over b (b = 0.25 m: a power of two, so the products are
  // exact); the other probes are per point or per line and do not change.
  auto c = probeCase();
  const Particles<2> p = wallsAt100Pa(c);
  const ProbeConfig f = rightWallForce();
  const ProbeConfig v = leftHalfVolume();
  const auto per_width_force = createProbe<2>(f, c)->sample(p);
  const auto per_width_volume = createProbe<2>(v, c)->sample(p);
  c.output.width = 0.25;
  const auto force = createProbe<2>(f, c);
  const auto volume = createProbe<2>(v, c);
  EXPECT_EQ(force->columns(), (std::vector<std::string>{"Fx [N/m]", "Fy [N/m]", "F [N/m]", "Fx [N]",
                                                        "Fy [N]", "F [N]"}));
  EXPECT_EQ(volume->columns(), (std::vector<std::string>{"V [m^2]", "V [m^3]"}));
  const auto fs = force->sample(p);
  ASSERT_EQ(fs.size(), 6u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(fs[k], per_width_force[k]);
    EXPECT_EQ(fs[k + 3], 0.25 * per_width_force[k]);
  }
  EXPECT_NEAR(fs[3], 0.25 * 100 * 0.06, 1e-9);  // 6 N/m over 0.25 m: 1.5 N
  const auto vs = volume->sample(p);
  ASSERT_EQ(vs.size(), 2u);
  EXPECT_EQ(vs[0], per_width_volume[0]);
  EXPECT_NEAR(vs[1], 0.25 * 0.05 * 0.04, 1e-12);  // 0.002 m² over 0.25 m: 5e-4 m³
  ProbeConfig pr = probe("pressure");
  pr.point = {0.05, 0.02};
  EXPECT_EQ(createProbe<2>(pr, c)->columns(), std::vector<std::string>{"p [Pa]"});
}

TEST(Probes, AProbeThatCanReadNothingIsRefusedBeforeTheRun) {
  CaseConfig c = probeCase();  // l0 = 5 mm, tank interior 0.1 x 0.06 m, 3 layers
  const Particles<2> p = buildParticles<2>(c);
  // The guard box by hand: the particles span x −0.0125..0.1125 and y −0.0125..0.0575 (the
  // outer dummy layer at −2.5 l0, the walls up to the tank's top); padded by half the
  // largest side, 0.125 / 2.
  const auto guard = guardBox(c, p);
  EXPECT_NEAR(guard.min[0], -0.075, 1e-12);
  EXPECT_NEAR(guard.max[0], 0.175, 1e-12);
  EXPECT_NEAR(guard.min[1], -0.075, 1e-12);
  EXPECT_NEAR(guard.max[1], 0.12, 1e-12);

  auto refusal = [&](const ProbeConfig& pc) {
    c.probes = {pc};
    c.probes[0].line = 7;
    try {
      checkProbesCanMeasure(c, p, guard);
    } catch (const CaseError& e) {
      EXPECT_EQ(e.file(), "test.toml");
      EXPECT_EQ(e.line(), 7);
      return e.message();
    }
    return std::string("accepted");
  };
  // Probes that measure, including a pressure point in the air above the tank (water may
  // come) and one 2 l0 from the left wall's particles, within its radius 2.1 l0.
  EXPECT_EQ(refusal(rightWallForce()), "accepted");
  EXPECT_EQ(refusal(leftHalfVolume()), "accepted");
  ProbeConfig air = probe("pressure");
  air.point = {0.17, 0.11};
  EXPECT_EQ(refusal(air), "accepted");
  ProbeConfig wall = probe("pressure");
  wall.from = "wall";
  wall.point = {0.0075, 0.0325};  // the left wall's particle at (−0.0025, 0.0325) is 10 mm away
  EXPECT_EQ(refusal(wall), "accepted");
  ProbeConfig line = probe("elevation");
  line.x = 0.03;
  EXPECT_EQ(refusal(line), "accepted");
  ProbeConfig solid = probe("pressure");  // inside the left wall, 3.5 mm behind its face layer
  solid.point = {-0.006, 0.03};
  EXPECT_EQ(refusal(solid), "accepted");
  EXPECT_EQ(refusal(probe("front")), "accepted");

  // Probes that cannot: each message says why and where the probe could measure.
  ProbeConfig force = rightWallForce();
  force.region_min = {0.5, -1.0};
  EXPECT_NE(refusal(force).find("holds none of the"), std::string::npos);
  // The water's middle: the nearest wall particles, (0.0475, −0.0025) and (0.0525, −0.0025) on the
  // floor, are √(2.5² + 22.5²) = 22.6 mm away.
  wall.point = {0.05, 0.02};
  const std::string inside = refusal(wall);
  EXPECT_TRUE(inside.starts_with(
      "probe \"pressure\" would read 0 all run: it averages wall particles (from = \"wall\") "
      "and none lies within its radius 10.5 mm of the point (0.05, 0.02); the nearest is at "))
      << inside;
  EXPECT_NE(inside.find(", 22.6 mm away: move the point onto a wall face"), std::string::npos)
      << inside;
  ProbeConfig far = probe("pressure");
  far.point = {0.2, 0.02};  // 0.2 − 10.5 mm is beyond the guard box's 0.175
  EXPECT_NE(refusal(far).find("the point (0.2, 0.02) lies outside the domain"), std::string::npos);
  // Deeper in the left wall (its particles at x = −2.5, −7.5, −12.5 mm): the nearest wall
  // particles, (−0.0025, 0.0275) and (−0.0025, 0.0325), are √(11.5² + 2.5²) = 11.8 mm away,
  // beyond the radius 10.5 mm.
  solid.point = {-0.014, 0.03};
  EXPECT_NE(refusal(solid).find("the point lies inside body \"tank\", behind its wall "
                                "particles, where no fluid goes, and of those none lies within "
                                "its radius 10.5 mm of the point (-0.014, 0.03); the nearest is "
                                "at (-0.0025, 0.0"),
            std::string::npos)
      << refusal(solid);
  EXPECT_NE(refusal(solid).find("), 11.8 mm away: move the point into the fluid"),
            std::string::npos);
  line.x = 0.3;
  EXPECT_NE(refusal(line).find("the line x = 0.3 m lies outside the domain"), std::string::npos);
  ProbeConfig box = leftHalfVolume();
  box.region_min = {0.3, 0.0};
  box.region_max = {0.4, 1.0};
  EXPECT_NE(refusal(box).find("lies outside the domain"), std::string::npos);
}
