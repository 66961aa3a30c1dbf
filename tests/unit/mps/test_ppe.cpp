// The PPE (mps/ppe.hpp): an SPD matrix whose PCG solve agrees with a direct (Eigen LDLᵀ) one,
// the higher-order Laplacian, the surface band's penalty, narrow and wide column storage.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <vector>

#include "../test_helpers.hpp"
#include "case/geometry.hpp"
#include "mps/kernel.hpp"
#include "mps/neighbors.hpp"
#include "mps/operators.hpp"
#include "mps/ppe.hpp"
#include "mps/solver.hpp"

using namespace greenmps;

namespace {
struct PpeFixture {
  CaseConfig config = test::tankCase(0.1, 0.04, 0.06, 0.005);
  Particles<2> p = buildParticles<2>(config);
  MpsSolver<2> solver{solverSetup<2>(config)};
  PpeFixture() {
    solver.initialize(p);
    solver.step(p, 1e-4);
  }
  Eigen::SparseMatrix<double> eigenMatrix() const {
    const CsrMatrix& a = solver.lastMatrix();
    std::vector<Eigen::Triplet<double>> t;
    for (std::size_t i = 0; i < a.rows; ++i) {
      t.emplace_back(static_cast<int>(i), static_cast<int>(i), a.diag[i]);
      for (std::uint32_t k = a.start[i]; k < a.start[i + 1]; ++k)
        t.emplace_back(static_cast<int>(i), a.column(i, k), static_cast<double>(a.val[k]));
    }
    Eigen::SparseMatrix<double> m(static_cast<long>(a.rows), static_cast<long>(a.rows));
    m.setFromTriplets(t.begin(), t.end());
    return m;
  }
};
}  // namespace

TEST(Ppe, MatrixIsSymmetricPositiveDefinite) {
  PpeFixture f;
  const Eigen::MatrixXd a(f.eigenMatrix());
  ASSERT_GT(a.rows(), 50);
  EXPECT_LT((a - a.transpose()).cwiseAbs().maxCoeff(), 1e-12 * a.cwiseAbs().maxCoeff());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a);
  const double lo = eig.eigenvalues().minCoeff();
  const double hi = eig.eigenvalues().maxCoeff();
  EXPECT_GT(lo, 0.0);
  // SPEC §2: the compressibility term bounds the condition number (≈ 400–600 at the
  // paper's Δt); at this small Δt = 1e-4 s and l0 = 5 mm it must stay in that order.
  EXPECT_LT(hi / lo, 5000.0);
}

// The off-diagonal entries are stored in float, the diagonal in double as the sum of the
// stored entries plus the shift: a row whose neighbours all carry unknowns sums to the shift
// α_c ρ/Δt² up to double rounding (~1e-14 of it here). With the diagonal summed from the
// unrounded entries the rows would sum to the shift ± ~1e-7 of it (about 50 entries of
// ~1e3 rounded by 2⁻²⁴, against a shift of 1e3): a tiny, but needless, perturbation of the
// artificial compressibility from row to row.
TEST(Ppe, FloatEntriesKeepTheRowSumsExactlyTheShift) {
  PpeFixture f;
  const CsrMatrix& a = f.solver.lastMatrix();
  const double shift = f.config.method.compressibility * f.config.physics.density / (1e-4 * 1e-4);
  std::vector<std::int32_t> unknown_of, particle_of;
  numberUnknowns(f.p, unknown_of, particle_of);
  const double re = f.config.method.re_large * f.config.particles.spacing;
  std::size_t checked = 0;
  for (std::size_t row = 0; row < a.rows; ++row) {
    const std::size_t i = static_cast<std::size_t>(particle_of[row]);
    bool all_unknown = true;
    for (std::size_t j = 0; j < f.p.size(); ++j) {
      if (j == i || f.p.kind[j] == Kind::dummy || unknown_of[j] >= 0) continue;
      if ((f.p.position[j] - f.p.position[i]).norm() < re) all_unknown = false;
    }
    if (!all_unknown) continue;
    double sum = a.diag[row];
    for (std::uint32_t k = a.start[row]; k < a.start[row + 1]; ++k)
      sum += static_cast<double>(a.val[k]);
    EXPECT_NEAR(sum, shift, 1e-10 * shift) << "row " << row << ", diagonal " << a.diag[row];
    ++checked;
  }
  EXPECT_GT(checked, 20u);
}

TEST(Ppe, ConjugateGradientMatchesDirectSolve) {
  PpeFixture f;
  const CsrMatrix& a = f.solver.lastMatrix();
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> b(a.rows), x(a.rows, 0.0);
  for (auto& v : b) v = n(rng);
  CgWorkspace w;
  const CgResult r = solveCg(a, b, x, 1e-12, 5000, PpePreconditioner::jacobi, w);
  EXPECT_TRUE(r.converged);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(f.eigenMatrix());
  const Eigen::VectorXd ref = ldlt.solve(Eigen::Map<Eigen::VectorXd>(b.data(), b.size()));
  const Eigen::VectorXd got = Eigen::Map<Eigen::VectorXd>(x.data(), x.size());
  // ‖x − x_ref‖/‖x_ref‖ ≤ κ · tol: κ < 5000 (test above), tol 1e-12.
  EXPECT_LT((got - ref).norm() / ref.norm(), 5e-9);
}

TEST(Ppe, WarmStartFromSolutionNeedsNoIteration) {
  PpeFixture f;
  const CsrMatrix& a = f.solver.lastMatrix();
  std::vector<double> b(a.rows, 1.0), x(a.rows, 0.0);
  CgWorkspace w;
  solveCg(a, b, x, 1e-10, 5000, PpePreconditioner::jacobi, w);
  const CgResult again = solveCg(a, b, x, 1e-10, 5000, PpePreconditioner::jacobi, w);
  EXPECT_EQ(again.iterations, 0);
}

TEST(Ppe, DummyParticlesHaveNoEquationAndSurfaceIsDirichlet) {
  PpeFixture f;
  std::vector<std::int32_t> unknown_of, particle_of;
  numberUnknowns(f.p, unknown_of, particle_of);
  std::size_t dummies = 0, surface = 0;
  for (std::size_t i = 0; i < f.p.size(); ++i) {
    if (f.p.kind[i] == Kind::dummy) {
      ++dummies;
      EXPECT_EQ(unknown_of[i], -1);
      EXPECT_EQ(f.p.pressure[i], 0.0);
    }
    if (f.p.kind[i] == Kind::fluid && f.p.surface[i]) {
      ++surface;
      EXPECT_EQ(unknown_of[i], -1);
      EXPECT_EQ(f.p.pressure[i], 0.0);
    }
  }
  EXPECT_GT(dummies, 0u);
  EXPECT_GT(surface, 0u);
}

namespace {
/// A fully wet lattice block (every particle an unknown), its lists and the PPE coefficients
/// of a 0.01 m lattice; `order` puts particle order[k] at place k.
struct LatticePpe {
  Particles<2> p;
  NeighborList<2> nl{0.04, 0.003};
  std::vector<std::int32_t> unknown_of, particle_of;
  PpeCoefficients coef;
  LatticePpe(int nx, int ny, const std::vector<std::int32_t>& order) {
    const Particles<2> block = test::fluidBlock(nx, ny, 0.01);
    for (const auto k : order) p.add(block.position[static_cast<std::size_t>(k)], Kind::fluid, -1);
    for (std::size_t k = 0; k < order.size(); ++k) p.id[k] = order[k];
    nl.build(p);
    numberUnknowns(p, unknown_of, particle_of);
    coef.re_large = 0.04;
    const auto c = latticeConstants<2>(0.04, 0.01);
    coef.lambda0 = c.lambda0;
    coef.pnd0_large = c.pnd0;
    coef.compressibility = 1000.0 * 1e-8 / (1e-4 * 1e-4);
  }
};
std::vector<std::int32_t> identityOrder(std::size_t n) {
  std::vector<std::int32_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = static_cast<std::int32_t>(k);
  return order;
}
}  // namespace

// method.ppe_laplacian = PpeLaplacian::higher_order: the PPE row of an interior particle of a full
// lattice, applied to φ = x² + 3y², is −∇²φ = −8 exactly (with no shift), as the standard
// Laplacian's is by λ0: the pair weight K/r³ with K = 2d/Σ 1/r is normalised on the same
// lattice, and odd moments vanish. The raw Khayyer–Gotoh weight 3 r_e/(pnd0 r³) gives 1.677
// times the Laplacian there (r_e = 4 l0): the normalisation is the point of the test. Its
// entries are still symmetric and sum, with the shift, to the diagonal. r_e = 4.01 l0: 48
// neighbours, the lattice's 4 points at 4 l0 in without doubt (at r_e = 4 l0 they are in or
// out of the support by the rounding of their coordinates (w(r_e) = 0 makes that harmless for the
// standard weight; K/r_e³ is 1/64 of the nearest neighbour's: the higher-order Laplacian is
// discontinuous at r_e, as published).
TEST(Ppe, HigherOrderLaplacianIsExactForAQuadraticOnTheLattice) {
  LatticePpe f(21, 21, identityOrder(441));
  const auto lattice = latticeConstants<2>(0.0401, 0.01);
  for (const bool higher : {false, true}) {
    PpeCoefficients coef = f.coef;
    coef.re_large = 0.0401;
    coef.lambda0 = lattice.lambda0;
    coef.pnd0_large = lattice.pnd0;
    coef.compressibility = 0.0;
    coef.higher_order = higher ? 4.0 / lattice.inverse_sum : 0.0;
    CsrMatrix a;
    assemblePpeMatrix(f.p, f.nl, f.unknown_of, f.particle_of, coef, a);
    std::vector<double> phi(a.rows);
    for (std::size_t row = 0; row < a.rows; ++row) {
      const auto& x = f.p.position[static_cast<std::size_t>(f.particle_of[row])];
      phi[row] = x[0] * x[0] + 3.0 * x[1] * x[1];
    }
    std::vector<double> aphi;
    a.multiply(phi, aphi);
    const std::size_t centre = static_cast<std::size_t>(f.unknown_of[10 * 21 + 10]);
    // 1e-5: the entries are floats (relative 6e-8 each, about 44 of them of ~1e4 · 1e-4).
    EXPECT_NEAR(aphi[centre], -8.0, 1e-5) << (higher ? "higher-order" : "standard");
    double off = 0.0;
    for (std::uint32_t k = a.start[centre]; k < a.start[centre + 1]; ++k)
      off += static_cast<double>(a.val[k]);
    EXPECT_NEAR(a.diag[centre] + off, 0.0, 1e-12 * a.diag[centre]);
    EXPECT_EQ(a.start[centre + 1] - a.start[centre], 48u);
  }
  const auto at4 = latticeConstants<2>(0.04, 0.01);
  EXPECT_NEAR(3.0 * 0.04 / at4.pnd0 / (4.0 / at4.inverse_sum), 1.677, 1e-3);
}

// method.surface_band: the penalty k s/(1 − s) on one particle's diagonal takes its pressure
// from the sharp test's unknown (s = 0, bit for bit) to its Dirichlet 0 (s → 1), and the other
// pressures to the solve with that particle Dirichlet. A lattice block with its top row
// Dirichlet (and the bottom row, so that the band particle's row is not its particle index),
// b = 1: the matrix is an M-matrix (positive diagonal, negative off-diagonal, diagonally
// dominant), so its solution is positive and falls in every entry as a diagonal grows (a
// theorem: the band particle strictly, every other entry to the solve's 1e-9 relative). At
// s = 1 − 1e-4 the penalty is 1e4 k against a diagonal of about k + the shift, so the
// particle keeps < 1e-3 of its pressure and the others come within 1e-3 of the Dirichlet
// solve (CG to 1e-12).
TEST(Ppe, BandPenaltyTakesAPressureFromItsUnknownToTheDirichletZero) {
  LatticePpe f(20, 12, identityOrder(240));
  for (std::size_t i = 11 * 20; i < 240; ++i) f.p.surface[i] = 1;
  for (std::size_t i = 0; i < 20; ++i) f.p.surface[i] = 1;
  const std::size_t band_particle = 10 * 20 + 9;  // just below the Dirichlet row
  const double k = 2.0 * 2 / f.coef.lambda0;
  auto solve = [&](double s, bool dirichlet) {
    f.p.surface[band_particle] = dirichlet ? 1 : 0;
    numberUnknowns(f.p, f.unknown_of, f.particle_of);
    std::vector<double> penalty(f.p.size(), 0.0);
    penalty[band_particle] = k * s / (1.0 - s);
    PpeCoefficients coef = f.coef;
    coef.penalty = &penalty;
    CsrMatrix a;
    assemblePpeMatrix(f.p, f.nl, f.unknown_of, f.particle_of, coef, a);
    std::vector<double> b(a.rows, 1.0), x(a.rows, 0.0), pressure(f.p.size(), 0.0);
    CgWorkspace w;
    EXPECT_TRUE(solveCg(a, b, x, 1e-12, 5000, PpePreconditioner::jacobi, w).converged);
    for (std::size_t row = 0; row < a.rows; ++row)
      pressure[static_cast<std::size_t>(f.particle_of[row])] = x[row];
    return pressure;
  };
  // Without a penalty vector: the sharp test's unknown.
  f.p.surface[band_particle] = 0;
  numberUnknowns(f.p, f.unknown_of, f.particle_of);
  CsrMatrix plain;
  assemblePpeMatrix(f.p, f.nl, f.unknown_of, f.particle_of, f.coef, plain);
  std::vector<double> b(plain.rows, 1.0), x(plain.rows, 0.0);
  CgWorkspace w;
  ASSERT_TRUE(solveCg(plain, b, x, 1e-12, 5000, PpePreconditioner::jacobi, w).converged);
  ASSERT_NE(f.unknown_of[band_particle], static_cast<std::int32_t>(band_particle));
  const std::vector<double> open = solve(0.0, false);
  ASSERT_EQ(open[band_particle], x[static_cast<std::size_t>(f.unknown_of[band_particle])]);
  ASSERT_GT(open[band_particle], 0.0);
  const std::vector<double> dirichlet = solve(0.0, true);
  std::vector<double> before = open, last;
  const double top = *std::max_element(open.begin(), open.end());
  for (const double s : {0.25, 0.5, 0.75, 0.99, 1.0 - 1e-4}) {
    last = solve(s, false);
    EXPECT_GT(last[band_particle], 0.0) << s;
    EXPECT_LT(last[band_particle], before[band_particle]) << s;
    for (std::size_t i = 0; i < f.p.size(); ++i)
      ASSERT_LE(last[i], before[i] + 1e-9 * top) << "particle " << i << ", s = " << s;
    before = last;
  }
  EXPECT_LT(last[band_particle], 1e-3 * open[band_particle]);
  double worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < f.p.size(); ++i) {
    if (i == band_particle) continue;
    worst = std::max(worst, std::abs(last[i] - dirichlet[i]));
    scale = std::max(scale, std::abs(dirichlet[i]));
  }
  EXPECT_LT(worst, 1e-3 * scale);
}

// The solver's wiring of method.surface_band: a surface-row particle lowered until its pnd is
// in the band's lower half (β − ε, β), where the sharp test makes it Dirichlet, keeps an
// equation (one unknown more than with the sharp test), and its PPE diagonal is the
// Laplacian's plus k s/(1 − s), k = 2d/λ0, s = 3/4. At rest and without
// gravity the predictor leaves every particle where it is, so the matrix is assembled at the
// positions set here; the expected diagonal is summed over them by brute force (the float
// entries and the double Dirichlet terms, 1e-6 relative for the float rounding of ~50 entries).
TEST(Ppe, SolverGivesABandParticleAnEquationWithItsPenalty) {
  CaseConfig c = test::tankCase(0.1, 0.04, 0.06, 0.005);
  c.physics.gravity = {0.0, 0.0};
  c.method.particle_order =
      ParticleOrder::input;  // no reordering: particle indices stay as set here
  const double l0 = c.particles.spacing, beta = c.method.surface_beta, band = 0.01;
  Particles<2> p = buildParticles<2>(c);
  // The fluid particle at the top of the middle column, lowered into the row below until its
  // pnd over r_e,small is at β − ε/2 (s = 3/4): bisection on the lowering.
  std::size_t top = p.size();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind[i] == Kind::fluid && std::abs(p.position[i][0] - 0.0475) < 1e-9 &&
        (top == p.size() || p.position[i][1] > p.position[top][1]))
      top = i;
  ASSERT_LT(top, p.size());
  const double re = c.method.re_small * l0;
  const double pnd0 = latticeConstants<2>(re, l0).pnd0;
  const double y0 = p.position[top][1];
  auto ratioAt = [&](double drop) {
    Particles<2> q = p;
    q.position[top][1] = y0 - drop;
    NeighborList<2> nl(re, 0.0);
    nl.build(q);
    std::vector<double> pnd;
    computePnd(q, nl, re, pnd);
    return pnd[top] / pnd0;
  };
  double lo = 0.0, hi = 0.6 * l0;  // the ratio rises as the particle sinks into the row below
  ASSERT_LT(ratioAt(lo), beta - 0.5 * band);
  ASSERT_GT(ratioAt(hi), beta - 0.5 * band);
  for (int k = 0; k < 40; ++k) {
    const double mid = 0.5 * (lo + hi);
    (ratioAt(mid) < beta - 0.5 * band ? lo : hi) = mid;
  }
  p.position[top][1] = y0 - 0.5 * (lo + hi);
  const double ratio = ratioAt(0.5 * (lo + hi));
  ASSERT_NEAR(ratio, beta - 0.5 * band, 1e-9);

  auto stepWith = [&](double eps, Particles<2>& q) {
    CaseConfig cc = c;
    cc.method.surface_band = eps;
    MpsSolver<2> solver{solverSetup<2>(cc)};
    solver.initialize(q);
    solver.step(q, c.time.step);
    return solver.lastMatrix();
  };
  Particles<2> sharp_p = p, band_p = p;
  const CsrMatrix sharp = stepWith(0.0, sharp_p);
  const CsrMatrix banded = stepWith(band, band_p);
  EXPECT_EQ(sharp_p.surface[top], 1);  // the sharp test: pnd below β, Dirichlet
  EXPECT_EQ(band_p.surface[top], 0);   // the band: an equation
  EXPECT_EQ(banded.rows, sharp.rows + 1);

  std::vector<std::int32_t> unknown_of, particle_of;
  numberUnknowns(band_p, unknown_of, particle_of);
  ASSERT_EQ(particle_of.size(), banded.rows);
  const auto row = static_cast<std::size_t>(unknown_of[top]);
  const auto large = latticeConstants<2>(c.method.re_large * l0, l0);
  const double cw = 2.0 * 2 / (large.lambda0 * large.pnd0);
  const double re_l = c.method.re_large * l0;
  double expected = c.method.compressibility * c.physics.density / (c.time.step * c.time.step);
  for (std::size_t j = 0; j < p.size(); ++j) {
    if (j == top || p.kind[j] == Kind::dummy) continue;
    const double r2 = (p.position[j] - p.position[top]).squaredNorm();
    if (r2 < re_l * re_l) expected += cw * weightFromSquared(r2, re_l);
  }
  const double s = 0.75;
  const double penalty = 2.0 * 2 / large.lambda0 * s / (1.0 - s);
  EXPECT_NEAR(banded.diag[row], expected + penalty, 1e-6 * (expected + penalty));
  EXPECT_GT(penalty, 1e-3 * expected);  // the check sees the penalty, not only the rest
}

// The 16-bit column offsets and the 32-bit columns hold the same matrix, and the SpMV sums a
// row in the same order either way: the products are equal bit for bit.
TEST(Ppe, NarrowAndWideColumnsGiveTheSameProductBitForBit) {
  LatticePpe f(40, 30, identityOrder(1200));
  CsrMatrix narrow, wide;
  assemblePpeMatrix(f.p, f.nl, f.unknown_of, f.particle_of, f.coef, narrow);
  assemblePpeMatrix(f.p, f.nl, f.unknown_of, f.particle_of, f.coef, wide, /*max_offset=*/10);
  ASSERT_FALSE(narrow.wide);  // a row's neighbours are ±4 lattice rows of 40: offsets ≤ 164
  ASSERT_TRUE(wide.wide);
  ASSERT_EQ(narrow.entries(), wide.entries());
  EXPECT_EQ(narrow.offset.size(), narrow.entries());
  EXPECT_TRUE(narrow.col_wide.empty());
  EXPECT_TRUE(wide.offset.empty());
  for (std::size_t i = 0; i < narrow.rows; ++i)
    for (std::uint32_t k = narrow.start[i]; k < narrow.start[i + 1]; ++k)
      ASSERT_EQ(narrow.column(i, k), wide.column(i, k)) << i;
  EXPECT_EQ(narrow.val, wide.val);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> x(narrow.rows), y_narrow, y_wide;
  for (auto& v : x) v = n(rng);
  narrow.multiply(x, y_narrow);
  wide.multiply(x, y_wide);
  EXPECT_EQ(y_narrow, y_wide);
}

// Particles far from cell order (a shuffled lattice of 34 000, so neighbours' unknowns lie
// up to n apart) get the wide storage by themselves, and hold the same matrix as the sorted
// lattice, entry by entry through the particle ids.
TEST(Ppe, ColumnsTooFarForOffsetsAreStoredWide) {
  const int nx = 200, ny = 170;
  std::vector<std::int32_t> order = identityOrder(nx * ny);
  std::mt19937 rng(5);
  std::shuffle(order.begin(), order.end(), rng);
  LatticePpe shuffled(nx, ny, order);
  LatticePpe sorted(nx, ny, identityOrder(nx * ny));
  CsrMatrix a_shuffled, a_sorted;
  assemblePpeMatrix(shuffled.p, shuffled.nl, shuffled.unknown_of, shuffled.particle_of,
                    shuffled.coef, a_shuffled);
  assemblePpeMatrix(sorted.p, sorted.nl, sorted.unknown_of, sorted.particle_of, sorted.coef,
                    a_sorted);
  EXPECT_TRUE(a_shuffled.wide);
  EXPECT_FALSE(a_sorted.wide);  // offsets ≤ 4 rows of 200 + 4
  ASSERT_EQ(a_shuffled.entries(), a_sorted.entries());
  // Row of particle id q in each, as (column's id → value).
  auto row = [](const LatticePpe& f, const CsrMatrix& a, std::size_t r) {
    std::map<std::int32_t, float> m;
    for (std::uint32_t k = a.start[r]; k < a.start[r + 1]; ++k)
      m[f.p.id[static_cast<std::size_t>(f.particle_of[a.column(r, k)])]] = a.val[k];
    return m;
  };
  for (std::size_t r = 0; r < a_shuffled.rows; r += 97) {
    const auto q = static_cast<std::size_t>(shuffled.p.id[shuffled.particle_of[r]]);
    ASSERT_EQ(row(shuffled, a_shuffled, r), row(sorted, a_sorted, q)) << "id " << q;
    // The diagonal sums the same terms in another order: equal to rounding.
    EXPECT_NEAR(a_shuffled.diag[r], a_sorted.diag[q], 1e-12 * a_sorted.diag[q]);
  }
}
