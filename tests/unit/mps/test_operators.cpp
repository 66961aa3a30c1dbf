// The MPS operators and free-surface detection (mps/operators.hpp) on lattices and analytic
// fields: Laplacian, gradient, divergence, the fused pass, shifting's gradient, NPCD and band.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "../test_helpers.hpp"
#include "case/geometry.hpp"
#include "mps/kernel.hpp"
#include "mps/method.hpp"
#include "mps/neighbors.hpp"
#include "mps/operators.hpp"

using namespace greenmps;

namespace {
// A 41 × 41 lattice; the centre particle has a full neighbourhood for r_e ≤ 4 l0.
struct LatticeFixture {
  double l0 = 0.01;
  Particles<2> p = test::fluidBlock(41, 41, 0.01);
  NeighborList<2> nl{4.0 * 0.01, 0.0};
  std::size_t centre = 20 * 41 + 20;
  LatticeFixture() { nl.build(p); }
};
}  // namespace

TEST(Operators, LaplacianOfQuadraticIsExactOnLattice) {
  // φ = x² + 3y²: ∇²φ = 8. On a full symmetric lattice the MPS Laplacian with λ0 from the
  // same lattice reproduces quadratics exactly (odd moments vanish).
  LatticeFixture f;
  std::vector<double> phi(f.p.size());
  for (std::size_t i = 0; i < phi.size(); ++i) {
    const auto& x = f.p.position[i];
    phi[i] = x[0] * x[0] + 3.0 * x[1] * x[1];
  }
  for (double re_l0 : {2.1, 4.0}) {
    const auto c = latticeConstants<2>(re_l0 * f.l0, f.l0);
    EXPECT_NEAR(laplacianAt(f.p, f.nl, phi, f.centre, re_l0 * f.l0, c.lambda0, c.pnd0), 8.0, 1e-9);
  }
}

TEST(Operators, GradientOfLinearIsExactOnLattice) {
  LatticeFixture f;
  std::vector<double> phi(f.p.size());
  for (std::size_t i = 0; i < phi.size(); ++i)
    phi[i] = 2.0 * f.p.position[i][0] - 5.0 * f.p.position[i][1] + 1.0;
  for (double re_l0 : {2.1, 4.0}) {
    const auto c = latticeConstants<2>(re_l0 * f.l0, f.l0);
    const Vec<2> g = gradientAt(f.p, f.nl, phi, f.centre, re_l0 * f.l0, c.pnd0);
    EXPECT_NEAR(g[0], 2.0, 1e-9);
    EXPECT_NEAR(g[1], -5.0, 1e-9);
  }
}

TEST(Operators, DivergenceOfLinearFieldIsExactOnLattice) {
  LatticeFixture f;
  std::vector<Vec<2>> u(f.p.size());
  for (std::size_t i = 0; i < u.size(); ++i)
    u[i] = Vec<2>(3.0 * f.p.position[i][0], -1.0 * f.p.position[i][1]);  // ∇·u = 2
  const auto c = latticeConstants<2>(2.1 * f.l0, f.l0);
  EXPECT_NEAR(divergenceAt(f.p, f.nl, u, f.centre, 2.1 * f.l0, c.pnd0), 2.0, 1e-9);
}

// The fused pass of the step (pnd* and the source's divergence together) gives the separate
// operators' values bit for bit (the same sums in the same order), on a disturbed lattice
// with a velocity field that is not linear, dummies left out of the divergence.
TEST(Operators, FusedPndAndDivergenceEqualTheSeparatePasses) {
  LatticeFixture f;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> jitter(-0.2 * f.l0, 0.2 * f.l0);
  for (auto& x : f.p.position) x += Vec<2>(jitter(rng), jitter(rng));
  for (std::size_t i = 0; i < f.p.size(); i += 7) f.p.kind[i] = Kind::dummy;
  f.nl.build(f.p);
  std::vector<Vec<2>> u(f.p.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    const auto& x = f.p.position[i];
    u[i] = Vec<2>(std::sin(40.0 * x[0]) * x[1], x[0] * x[0] - 3.0 * x[1]);
  }
  const double re = 2.1 * f.l0;
  const double pnd0 = latticeConstants<2>(re, f.l0).pnd0;
  std::vector<double> pnd_fused, pnd_alone;
  std::vector<double> div(f.p.size(), -1.0);
  computePndAndDivergence(f.p, f.nl, re, pnd0, u, pnd_fused,
                          [&](std::size_t i, double d) { div[i] = d; });
  computePnd(f.p, f.nl, re, pnd_alone);
  for (std::size_t i = 0; i < f.p.size(); ++i) {
    EXPECT_EQ(pnd_fused[i], pnd_alone[i]) << i;
    if (f.p.kind[i] == Kind::dummy)
      EXPECT_EQ(div[i], -1.0) << i;  // not stored
    else
      EXPECT_EQ(div[i], divergenceAt(f.p, f.nl, u, i, re, pnd0)) << i;
  }
}

// The concentration gradient of particle shifting: zero on the full lattice (odd moments
// vanish), and for the centre particle moved by δ along x it points along +x (towards the
// neighbours it came closer to: −D ∇C moves it back), with no y part (mirror symmetry) and,
// for δ ≪ l0, in proportion to δ (a restoring term, linear to O(δ²): halving δ = 0.02 l0
// halves it to 1 %).
TEST(Operators, ConcentrationGradientVanishesOnTheLatticeAndRestoresADisplacedParticle) {
  LatticeFixture f;
  const double re = 2.1 * f.l0;
  const double pnd0 = latticeConstants<2>(re, f.l0).pnd0;
  EXPECT_LT(concentrationGradientAt(f.p, f.nl, f.centre, re, pnd0).norm() * f.l0, 1e-12);
  const Vec<2> node = f.p.position[f.centre];
  auto gradientWhenMovedBy = [&](double delta) {
    f.p.position[f.centre] = node + Vec<2>(delta * f.l0, 0.0);
    return concentrationGradientAt(f.p, f.nl, f.centre, re, pnd0);
  };
  const Vec<2> g = gradientWhenMovedBy(0.02);
  const Vec<2> half = gradientWhenMovedBy(0.01);
  EXPECT_GT(g[0], 0.0);
  EXPECT_LT(std::abs(g[1]), 1e-12 * g[0]);
  EXPECT_NEAR(g[0] / half[0], 2.0, 0.02);
}

namespace {
/// Half-plane of fluid, 30 columns × 12 rows at l0 = 1 cm; the top row is the flat surface.
struct SurfaceBlock {
  double l0 = 0.01;
  double re = 2.1 * l0;
  Particles<2> p = test::fluidBlock(30, 12, l0);
  NeighborList<2> nl{re, 0.0};
  std::vector<double> pnd;
  double pnd0 = latticeConstants<2>(re, l0).pnd0;
  SurfaceBlock() {
    nl.build(p);
    computePnd(p, nl, re, pnd);
  }
};
}  // namespace

TEST(FreeSurface, CentroidDeviationMatchesLatticeValues) {
  // SPEC §2: σ = 0 inside, ≈ 0.49 l0 on the surface, ≈ 0.015 l0 one layer below. The exact
  // lattice sums are 2.1698/4.4198 = 0.4909 and 0.1/6.4897 = 0.0154.
  SurfaceBlock f;
  const double l0 = f.l0, re = f.re, pnd0 = f.pnd0;
  Particles<2>& p = f.p;
  const NeighborList<2>& nl = f.nl;
  const std::vector<double>& pnd = f.pnd;
  const std::size_t top = 11 * 30 + 15, below = 10 * 30 + 15, inside = 5 * 30 + 15;
  EXPECT_NEAR(centroidDeviation(p, nl, top, re) / l0, 0.4909, 1e-4);
  EXPECT_NEAR(centroidDeviation(p, nl, below, re) / l0, 0.0154, 1e-4);
  EXPECT_NEAR(centroidDeviation(p, nl, inside, re) / l0, 0.0, 1e-12);

  detectFreeSurface(p, nl, pnd, re, pnd0, 0.98, 0.2 * l0);
  EXPECT_EQ(p.surface[top], 1);
  EXPECT_EQ(p.surface[below], 0);
  EXPECT_EQ(p.surface[inside], 0);
  // The surface row fails the pnd test (4.4198 < β pnd0 = 6.409); the row below passes it.
  EXPECT_NEAR(pnd[top], 4.4198, 1e-4);
  EXPECT_GT(pnd[below], 0.98 * pnd0);
}

// method.surface_hysteresis: on a flat surface σ = 0.4909 l0 (SPEC §2 lattice value). With
// δ = 0.5 the surface row is not surface; with hysteresis h = 0.02 a particle already marked
// keeps its mark (σ > (δ − h) l0 = 0.48 l0 and pnd < (β + h) pnd0), an unmarked one does not.
TEST(FreeSurface, HysteresisKeepsAMarkedParticleInsideTheBand) {
  SurfaceBlock f;
  auto detect = [&](double hysteresis) {
    detectFreeSurface(f.p, f.nl, f.pnd, f.re, f.pnd0, 0.98, 0.5 * f.l0, false, hysteresis, f.l0);
  };
  const std::size_t top = 11 * 30 + 15, marked = 11 * 30 + 14, inside = 5 * 30 + 15;
  detect(0.0);
  ASSERT_EQ(f.p.surface[top], 0);  // σ = 0.4909 l0 < 0.5 l0
  ASSERT_EQ(f.p.surface[marked], 0);
  f.p.surface[marked] = 1;  // as if the previous step had marked it
  f.p.surface[inside] = 1;  // an interior particle outside the band (σ = 0) loses its mark
  detect(0.02);
  EXPECT_EQ(f.p.surface[top], 0);
  EXPECT_EQ(f.p.surface[marked], 1);
  EXPECT_EQ(f.p.surface[inside], 0);
  detect(0.0);  // no memory
  EXPECT_EQ(f.p.surface[marked], 0);
}

// method.surface_band = ε: detectFreeSurface at β + ε marks the candidates; relaxSurfaceBand
// unmarks those with pnd above (β − ε) pnd0 and gives them k s/(1 − s), with
// s = (β + ε − pnd/pnd0)/(2ε). Four surface-row particles are given pnd values across the
// band (the others keep the lattice's 4.4198, below it): s = 1/2 weighs k, s = 1/4 k/3.
TEST(FreeSurface, BandUnmarksInsideItWithAPenaltyOfSOverOneMinusS) {
  SurfaceBlock f;
  const double beta = 0.98, band = 0.01, k = 123.0;
  const std::size_t below = 11 * 30 + 10, middle = 11 * 30 + 12, upper = 11 * 30 + 14,
                    above = 11 * 30 + 16, plain = 11 * 30 + 18, inside = 5 * 30 + 15;
  f.pnd[below] = (beta - band - 1e-3) * f.pnd0;  // under the band: Dirichlet, as before
  f.pnd[middle] = beta * f.pnd0;                 // s = 1/2
  f.pnd[upper] = (beta + 0.5 * band) * f.pnd0;   // s = 1/4
  f.pnd[above] = (beta + band + 1e-3) * f.pnd0;  // over it: not a candidate, no equation change
  const std::size_t candidates =
      detectFreeSurface(f.p, f.nl, f.pnd, f.re, f.pnd0, beta + band, 0.2 * f.l0);
  ASSERT_EQ(f.p.surface[middle], 1);  // a candidate before the band is applied
  std::vector<double> penalty;
  const std::size_t marked = relaxSurfaceBand(f.p, f.pnd, f.pnd0, beta, band, k, penalty);
  EXPECT_EQ(f.p.surface[below], 1);
  EXPECT_EQ(f.p.surface[plain], 1);
  EXPECT_EQ(f.p.surface[middle], 0);
  EXPECT_EQ(f.p.surface[upper], 0);
  EXPECT_EQ(f.p.surface[above], 0);
  EXPECT_EQ(f.p.surface[inside], 0);
  EXPECT_EQ(penalty[below], 0.0);
  EXPECT_NEAR(penalty[middle], k, 1e-9 * k);
  EXPECT_NEAR(penalty[upper], k / 3.0, 1e-9 * k);
  EXPECT_EQ(penalty[above], 0.0);
  EXPECT_EQ(penalty[inside], 0.0);
  EXPECT_EQ(marked, candidates - 2u);  // the two in the band no longer count
}

TEST(FreeSurface, IsolatedParticleIsSurface) {
  Particles<2> p;
  p.add(Vec<2>(0.0, 0.0), Kind::fluid, -1);
  p.add(Vec<2>(0.01, 0.0), Kind::fluid, -1);
  NeighborList<2> nl(0.021, 0.0);
  nl.build(p);
  std::vector<double> pnd;
  computePnd(p, nl, 0.021, pnd);
  detectFreeSurface(p, nl, pnd, 0.021, 6.5397, 0.98, 0.002);
  EXPECT_EQ(p.surface[0], 1);
  EXPECT_EQ(p.surface[1], 1);
}

// method.wall_surface = WallSurface::pnd: the wall particle of a side wall at the water line has a
// pnd deficit (the fluid above it is missing) but a small centroid deviation (the wall goes on
// above it), so the fluid's NPCD test keeps it solved; the pnd test alone marks it surface.
TEST(FreeSurface, WaterLineWallParticleIsSurfaceOnlyWithThePndTest) {
  const double l0 = 0.005;
  CaseConfig config = test::tankCase(0.1, 0.04, 0.06, l0);
  Particles<2> p = buildParticles<2>(config);
  const double re = 2.1 * l0;
  NeighborList<2> nl(re, 0.0);
  nl.build(p);
  std::vector<double> pnd;
  computePnd(p, nl, re, pnd);
  const double pnd0 = latticeConstants<2>(re, l0).pnd0;
  double top = -1.0;  // centre height of the top fluid row
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind[i] == Kind::fluid) top = std::max(top, p.position[i][1]);
  // The left wall's particle beside the top fluid row, and one 4 rows deeper.
  std::ptrdiff_t waterline = -1, deep = -1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind[i] != Kind::wall || p.position[i][0] > 0.0) continue;
    if (std::abs(p.position[i][1] - top) < 0.25 * l0) waterline = static_cast<std::ptrdiff_t>(i);
    if (std::abs(p.position[i][1] - (top - 4 * l0)) < 0.25 * l0)
      deep = static_cast<std::ptrdiff_t>(i);
  }
  ASSERT_GE(waterline, 0);
  ASSERT_GE(deep, 0);
  const auto w = static_cast<std::size_t>(waterline), d = static_cast<std::size_t>(deep);
  // The premise: a pnd deficit without a large centroid deviation.
  ASSERT_LT(pnd[w], 0.98 * pnd0);
  ASSERT_LT(centroidDeviation(p, nl, w, re), 0.2 * l0);

  detectFreeSurface(p, nl, pnd, re, pnd0, 0.98, 0.2 * l0);  // the paper's test everywhere
  EXPECT_EQ(p.surface[w], 0);
  EXPECT_EQ(p.surface[d], 0);
  const std::vector<std::uint8_t> npcd = p.surface;
  detectFreeSurface(p, nl, pnd, re, pnd0, 0.98, 0.2 * l0, true);
  EXPECT_EQ(p.surface[w], 1);
  EXPECT_EQ(p.surface[d], 0);
  for (std::size_t i = 0; i < p.size(); ++i) {  // fluid particles keep the NPCD result
    if (p.kind[i] == Kind::fluid) {
      EXPECT_EQ(p.surface[i], npcd[i]) << i;
    }
  }
}

// The corrected gradient (pressure_gradient = "corrected") is first-order consistent: on a
// disordered particle set, and at a free surface where half the neighbourhood is missing, it
// returns the gradient of a linear field exactly, where the plain MPS gradient is off by tens
// of per cent.
TEST(Operators, CorrectedGradientOfLinearIsExactOnADisorderedSet) {
  LatticeFixture f;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(-0.25 * f.l0, 0.25 * f.l0);
  for (auto& x : f.p.position) x += Vec<2>(jitter(rng), jitter(rng));
  f.nl.build(f.p);
  std::vector<double> phi(f.p.size());
  for (std::size_t i = 0; i < phi.size(); ++i)
    phi[i] = 2.0 * f.p.position[i][0] - 5.0 * f.p.position[i][1] + 1.0;
  const double re = 2.1 * f.l0;
  const auto c = latticeConstants<2>(re, f.l0);
  double plain_error = 0.0;
  for (std::size_t i : {f.centre, f.centre + 1, f.centre + 41, f.centre - 43}) {
    const Vec<2> g =
        correctedGradientAt(f.p, f.nl, phi, i, re, c.pnd0, kGradientCorrectionMinEigenvalue);
    EXPECT_NEAR(g[0], 2.0, 1e-9);
    EXPECT_NEAR(g[1], -5.0, 1e-9);
    plain_error = std::max(plain_error,
                           (gradientAt(f.p, f.nl, phi, i, re, c.pnd0) - Vec<2>(2.0, -5.0)).norm());
  }
  EXPECT_GT(plain_error, 0.1);  // the uncorrected gradient on the same set
  // The top row of the block (a free surface, half the neighbourhood missing).
  const std::size_t top = 40 * 41 + 20;
  const Vec<2> g =
      correctedGradientAt(f.p, f.nl, phi, top, re, c.pnd0, kGradientCorrectionMinEigenvalue);
  EXPECT_NEAR(g[0], 2.0, 1e-9);
  EXPECT_NEAR(g[1], -5.0, 1e-9);
  // A particle with one neighbour: the moment is singular, the plain gradient is kept.
  Particles<2> two = test::fluidBlock(2, 1, 0.01);
  NeighborList<2> nl2{re, 0.0};
  nl2.build(two);
  std::vector<double> phi2{0.0, 1.0};
  EXPECT_EQ(correctedGradientAt(two, nl2, phi2, 0, re, c.pnd0, kGradientCorrectionMinEigenvalue),
            gradientAt(two, nl2, phi2, 0, re, c.pnd0));
}
