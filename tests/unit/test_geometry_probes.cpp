// The lattice builder (kinds, layers, body ids, no overlaps, face areas) and the probes on
// hand-checkable configurations.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "case/case_loader.hpp"
#include "case/geometry.hpp"
#include "mps/neighbors.hpp"
#include "run/probes.hpp"
#include "test_helpers.hpp"

using namespace greenmps;

namespace {
/// A body of one box shape.
Body boxBody(const std::string& name, Point2 min, Point2 max) {
  Body b;
  b.name = name;
  Shape s;
  s.kind = "box";
  s.min = min;
  s.max = max;
  b.shapes.push_back(s);
  return b;
}
}  // namespace

TEST(Geometry, TankCountsLayersAndIds) {
  // Interior 0.1 × 0.06 m at l0 = 5 mm: 20 × 12 nodes; water 0.04 deep: 20 × 8 fluid.
  // Three layers: walls left/right 3 × 12 each, floor 3 × (20 + 6) → 72 + 78 = 150 solid;
  // the layer touching the interior (plus the inner corners) is wall: 12 + 12 + 20 + 2 = 46.
  const auto c = test::tankCase(0.1, 0.04, 0.06, 0.005);
  const Particles<2> p = buildParticles(c);
  EXPECT_EQ(p.count(Kind::fluid), 160u);
  EXPECT_EQ(p.count(Kind::wall) + p.count(Kind::dummy), 150u);
  EXPECT_EQ(p.count(Kind::wall), 46u);
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.body[i], p.kind[i] == Kind::fluid ? -1 : 0);
    if (p.kind[i] != Kind::wall) {
      EXPECT_EQ(p.area[i].norm(), 0.0);
    }
  }
}

TEST(Geometry, NoOverlappingParticles) {
  const auto c = test::tankCase(0.1, 0.04, 0.06, 0.005);
  const Particles<2> p = buildParticles(c);
  NeighborList<2> nl(0.005 * 0.999, 0.0);
  nl.build(p);
  EXPECT_EQ(nl.entries(), 0u);  // nothing closer than l0
}

TEST(Geometry, JitterMovesOnlyFluidWithinItsAmplitudeAndFollowsTheSeed) {
  // The ensemble option: every fluid particle displaced by less than jitter·l0 per
  // coordinate (exact bound of the uniform draw), walls and dummies untouched, the same
  // particles for the same seed and others for another seed.
  auto c = test::tankCase(0.1, 0.04, 0.06, 0.005);
  const Particles<2> lattice = buildParticles(c);
  c.particles.jitter = 0.05;
  c.particles.jitter_seed = 7;
  const Particles<2> a = buildParticles(c);
  const Particles<2> b = buildParticles(c);
  c.particles.jitter_seed = 8;
  const Particles<2> other = buildParticles(c);
  ASSERT_EQ(a.size(), lattice.size());
  const double bound = 0.05 * 0.005;
  double largest = 0.0, mean_x = 0.0;
  std::size_t moved = 0, differs = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Vec<2> d = a.position[i] - lattice.position[i];
    EXPECT_EQ(a.position[i], b.position[i]);  // same seed: bit for bit
    if (lattice.kind[i] != Kind::fluid) {
      EXPECT_EQ(d.norm(), 0.0);
      continue;
    }
    EXPECT_LT(std::abs(d[0]), bound);
    EXPECT_LE(std::abs(d[1]), bound);
    largest = std::max(largest, d.cwiseAbs().maxCoeff());
    mean_x += d[0];
    moved += d.norm() > 0.0;
    differs += other.position[i] != a.position[i];
  }
  const std::size_t fluid = lattice.count(Kind::fluid);
  EXPECT_EQ(moved, fluid);
  EXPECT_EQ(differs, fluid);
  // 160 uniform draws in [−b, b): the largest is above 0.9 b unless all 320 coordinates
  // fall inside ±0.9 b (probability 0.9^320 ≈ 2e−15); the mean is within 4 standard
  // deviations (b / √3 / √160) of zero.
  EXPECT_GT(largest, 0.9 * bound);
  EXPECT_LT(std::abs(mean_x / static_cast<double>(fluid)), 4.0 * bound / std::sqrt(3.0 * 160.0));
  // What a seed means, pinned: the first fluid particle moves by the amplitude times the
  // first two variates 2 (x >> 11) 2⁻⁵³ − 1 of MT19937-64 seeded with 7, computed with an
  // independent implementation of Matsumoto & Nishimura's generator (checked against the
  // C++ standard's 10 000th output for the default seed, 9981545732273789042):
  // x = 13915952638675311015, 17511516338625233250 → 0.508770608305716, 0.8986024057852884.
  std::size_t first = 0;
  while (lattice.kind[first] != Kind::fluid) ++first;
  const Vec<2> d0 = a.position[first] - lattice.position[first];
  EXPECT_NEAR(d0[0], bound * 0.508770608305716, 1e-16);  // positions ~0.1 m: ulp 1.4e-17
  EXPECT_NEAR(d0[1], bound * 0.8986024057852884, 1e-16);
}

// particles.packing = "hexagonal" in the hydrostatic tank (0.5 x 0.12 m of water, l0 = 4 mm):
// 0.5 / (1.0746 l0) = 116.3 columns and 0.12 / (0.9306 l0) = 32.2 rows round to 116 and 32;
// 16 rows of 116 and 16 of 115, at a/2 (a) from the sides and h/2 from floor and surface; the
// walls are those of the square packing; the pnd of every particle farther than r_e from the
// box's sides, summed over the built particles, is the lattice's pnd0.
TEST(Geometry, HexagonalRowsFillTheBoxAndGiveTheLatticePnd0) {
  auto c = test::tankCase(0.5, 0.12, 0.2, 0.004);
  const Particles<2> square = buildParticles(c);
  c.particles.packing = "hexagonal";
  const Particles<2> p = buildParticles(c);
  const HexagonalRows rows = fitHexagonalRows(0.5, 0.12, 0.004);
  EXPECT_EQ(rows.columns, 116);
  EXPECT_EQ(rows.rows, 32);
  EXPECT_DOUBLE_EQ(rows.a, 0.5 / 116);
  EXPECT_DOUBLE_EQ(rows.h, 0.12 / 32);
  EXPECT_EQ(p.count(Kind::fluid), 16u * 116u + 16u * 115u);
  EXPECT_EQ(p.count(Kind::wall), square.count(Kind::wall));
  EXPECT_EQ(p.count(Kind::dummy), square.count(Kind::dummy));
  double x0 = 1.0, x1 = -1.0, y0 = 1.0, y1 = -1.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind[i] == Kind::fluid) {
      x0 = std::min(x0, p.position[i][0]);
      x1 = std::max(x1, p.position[i][0]);
      y0 = std::min(y0, p.position[i][1]);
      y1 = std::max(y1, p.position[i][1]);
    }
  EXPECT_NEAR(x0, rows.a / 2, 1e-12);
  EXPECT_NEAR(x1, 0.5 - rows.a / 2, 1e-12);
  EXPECT_NEAR(y0, rows.h / 2, 1e-12);
  EXPECT_NEAR(y1, 0.12 - rows.h / 2, 1e-12);
  // Fluid pairs no closer than the rows' nearest distance, min(a, |(a/2, h)|) = a = 1.0776 l0;
  // fluid and wall no closer than the floor's gap, h/2 + l0/2 = 0.969 l0 (the sides' is a/2 +
  // l0/2 = 1.039 l0), and about that close where a column stands over a floor node (116
  // columns over 125 nodes: one within 0.1 l0 sideways, √(0.969² + 0.1²) < 0.975 l0).
  double fluid_fluid = 1.0, fluid_wall = 1.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      if (p.kind[i] != Kind::fluid && p.kind[j] != Kind::fluid) continue;
      const double r = (p.position[j] - p.position[i]).norm();
      double& nearest = p.kind[i] == p.kind[j] ? fluid_fluid : fluid_wall;
      nearest = std::min(nearest, r);
    }
  EXPECT_NEAR(fluid_fluid, rows.a, 1e-12);
  EXPECT_GE(fluid_wall, (rows.h + 0.004) / 2 - 1e-12);
  EXPECT_LT(fluid_wall, 0.975 * 0.004);
  // Both radii: r_e,small for pnd, r_e,large (4 l0) for the Laplacian's pnd0 and λ0.
  for (const double re : {2.1 * 0.004, 4.0 * 0.004}) {
    const LatticeConstants lattice = fluidLatticeConstants(c, re);
    std::size_t interior = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto& xi = p.position[i];
      if (p.kind[i] != Kind::fluid || xi[0] < re || xi[0] > 0.5 - re || xi[1] < re ||
          xi[1] > 0.12 - re)
        continue;
      double pnd = 0.0, wr2 = 0.0;
      for (std::size_t j = 0; j < p.size(); ++j) {
        const double r = (p.position[j] - xi).norm();
        if (j == i) continue;
        pnd += weight(r, re);
        wr2 += weight(r, re) * r * r;
      }
      EXPECT_NEAR(pnd, lattice.pnd0, 1e-9) << "particle at " << xi.transpose() << ", r_e " << re;
      EXPECT_NEAR(wr2 / pnd, lattice.lambda0, 1e-9 * lattice.lambda0) << xi.transpose();
      ++interior;
    }
    EXPECT_GT(interior, re < 0.01 ? 3000u : 2000u);
  }
}

TEST(Geometry, WallFaceAreasSumToWettedLengths) {
  // Face areas point from the body into the interior; summed over the tank they give the
  // interior perimeter: left wall +x·H_top, right wall −x·H_top, floor +y·W.
  const auto c = test::tankCase(0.1, 0.04, 0.06, 0.005);
  const Particles<2> p = buildParticles(c);
  double left = 0, right = 0, floor = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind[i] != Kind::wall) continue;
    if (p.area[i][0] > 0) left += p.area[i][0];
    if (p.area[i][0] < 0) right -= p.area[i][0];
    floor += p.area[i][1];
  }
  // The wall tops lie on the lattice edge, which counts as solid: they expose no face.
  EXPECT_NEAR(left, 0.06, 1e-12);
  EXPECT_NEAR(right, 0.06, 1e-12);
  EXPECT_NEAR(floor, 0.1, 1e-12);
}

TEST(Geometry, ThinPlateHasWallOnBothFaces) {
  // A 15 mm plate at l0 = 5 mm standing in the water: 3 nodes thick → wall, dummy, wall.
  auto c = test::tankCase(0.2, 0.1, 0.15, 0.005);
  c.bodies.push_back(boxBody("plate", {0.1, 0.0}, {0.115, 0.08}));
  const Particles<2> p = buildParticles(c);
  int wall_left = 0, wall_right = 0, dummy_mid = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.body[i] != 1 || p.position[i][1] > 0.07 || p.position[i][1] < 0.01) continue;
    const double x = p.position[i][0];
    if (std::abs(x - 0.1025) < 1e-9) wall_left += p.kind[i] == Kind::wall;
    if (std::abs(x - 0.1125) < 1e-9) wall_right += p.kind[i] == Kind::wall;
    if (std::abs(x - 0.1075) < 1e-9) dummy_mid += p.kind[i] == Kind::dummy;
  }
  EXPECT_EQ(wall_left, 12);
  EXPECT_EQ(wall_right, 12);
  EXPECT_EQ(dummy_mid, 12);
}

TEST(Geometry, EmptyFluidRegionIsRefused) {
  auto c = test::tankCase(0.1, 0.001, 0.06, 0.005);  // thinner than l0 / 2
  EXPECT_THROW(buildParticles(c), GeometryError);
}

// A body 1e300 m away (a case run with --force past its memory estimate) asks for a lattice of
// 2e302 columns: refused with that count, before any index is converted to an integer (the
// conversion overflowed, and the message read -9223372036854775808).
TEST(Geometry, ALatticeNoIntegerHoldsIsRefusedWithItsSize) {
  auto c = test::tankCase(0.2, 0.1, 0.15, 0.01);
  c.bodies.push_back(boxBody("far", {1e300, 0.0}, {2e300, 0.1}));
  try {
    (void)buildParticles(c);
    FAIL() << "a lattice of 2e302 columns was built";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("has 2e+302 x"), std::string::npos) << e.what();
  }
}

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
  Particles<2> p = buildParticles(c);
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
  Particles<2> p = buildParticles(c);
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
  const Particles<2> p = buildParticles(c);
  EXPECT_NEAR(createProbe<2>(leftHalfVolume(), c)->sample(p)[0], 0.05 * 0.04, 1e-12);
  ProbeConfig e = probe("elevation");
  e.x = 0.03;
  EXPECT_NEAR(createProbe<2>(e, c)->sample(p)[0], 0.04, 1e-12);
  ProbeConfig fr = probe("front");
  EXPECT_NEAR(createProbe<2>(fr, c)->sample(p)[0], 0.1, 1e-12);
}

// A particle of the hexagonal rows stands for a h of fluid: the whole box's volume is W H less
// the one particle each odd row lacks (16 a h, 0.43 % of it).
TEST(Probes, VolumeCountsTheHexagonalRowsParticleArea) {
  auto c = test::tankCase(0.5, 0.12, 0.2, 0.004);
  c.particles.packing = "hexagonal";
  const Particles<2> p = buildParticles(c);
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

TEST(Geometry, TankOutsideStaysDummyWhenLatticeIsWider) {
  // A body beyond the tank's right wall widens the lattice; the void outside the tank must
  // not wet the tank's outer face, which stays dummy.
  auto c = test::tankCase(0.1, 0.04, 0.06, 0.005);
  c.bodies.push_back(boxBody("post", {0.2, -0.015}, {0.22, 0.03}));
  const Particles<2> p = buildParticles(c);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.body[i] != 0) continue;
    if (std::abs(p.position[i][0] - 0.1125) < 1e-9 && p.position[i][1] > 0.0) {
      EXPECT_EQ(p.kind[i], Kind::dummy)
          << "outer column of the right wall at y " << p.position[i][1];
    }
  }
  std::size_t tank = 0;
  for (std::size_t i = 0; i < p.size(); ++i) tank += p.body[i] == 0;
  EXPECT_EQ(tank, 150u);
}

TEST(Probes, AProbeThatCanReadNothingIsRefusedBeforeTheRun) {
  CaseConfig c = probeCase();  // l0 = 5 mm, tank interior 0.1 x 0.06 m, 3 layers
  const Particles<2> p = buildParticles(c);
  // The guard box by hand: the particles span x −0.0125..0.1125 and y −0.0125..0.0575 (the
  // outer dummy layer at −2.5 l0, the walls up to the tank's top); padded by half the
  // largest side, 0.125 / 2.
  const BuiltBounds guard = guardBox(c, p);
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
