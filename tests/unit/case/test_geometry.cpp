// The lattice builder (case/geometry.hpp): kinds, layers, body ids, no overlaps, jitter, the
// hexagonal rows, face areas, thin plates, and the lattices it refuses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "../test_helpers.hpp"
#include "case/geometry.hpp"
#include "case/packing.hpp"
#include "mps/kernel.hpp"
#include "mps/neighbors.hpp"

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
  const Particles<2> p = buildParticles<2>(c);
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
  const Particles<2> p = buildParticles<2>(c);
  NeighborList<2> nl(0.005 * 0.999, 0.0);
  nl.build(p);
  EXPECT_EQ(nl.entries(), 0u);  // nothing closer than l0
}

TEST(Geometry, JitterMovesOnlyFluidWithinItsAmplitudeAndFollowsTheSeed) {
  // The ensemble option: every fluid particle displaced by less than jitter·l0 per
  // coordinate (exact bound of the uniform draw), walls and dummies untouched, the same
  // particles for the same seed and others for another seed.
  auto c = test::tankCase(0.1, 0.04, 0.06, 0.005);
  const Particles<2> lattice = buildParticles<2>(c);
  c.particles.jitter = 0.05;
  c.particles.jitter_seed = 7;
  const Particles<2> a = buildParticles<2>(c);
  const Particles<2> b = buildParticles<2>(c);
  c.particles.jitter_seed = 8;
  const Particles<2> other = buildParticles<2>(c);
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
  const Particles<2> square = buildParticles<2>(c);
  c.particles.packing = "hexagonal";
  const Particles<2> p = buildParticles<2>(c);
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
  const Particles<2> p = buildParticles<2>(c);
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
  const Particles<2> p = buildParticles<2>(c);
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
  EXPECT_THROW(buildParticles<2>(c), GeometryError);
}

// A body 1e300 m away (a case run with --force past its memory estimate) asks for a lattice of
// 2e302 columns: refused with that count, before any index is converted to an integer (the
// conversion overflowed, and the message read -9223372036854775808).
TEST(Geometry, ALatticeNoIntegerHoldsIsRefusedWithItsSize) {
  auto c = test::tankCase(0.2, 0.1, 0.15, 0.01);
  c.bodies.push_back(boxBody("far", {1e300, 0.0}, {2e300, 0.1}));
  try {
    (void)buildParticles<2>(c);
    FAIL() << "a lattice of 2e302 columns was built";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("has 2e+302 x"), std::string::npos) << e.what();
  }
}

TEST(Geometry, TankOutsideStaysDummyWhenLatticeIsWider) {
  // A body beyond the tank's right wall widens the lattice; the void outside the tank must
  // not wet the tank's outer face, which stays dummy.
  auto c = test::tankCase(0.1, 0.04, 0.06, 0.005);
  c.bodies.push_back(boxBody("post", {0.2, -0.015}, {0.22, 0.03}));
  const Particles<2> p = buildParticles<2>(c);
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
