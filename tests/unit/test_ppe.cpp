// The PPE matrix is symmetric positive definite, and the PCG solve agrees with a direct
// (Eigen LDLᵀ) solve of the same system.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <utility>

#include "case/geometry.hpp"
#include "mps/operators.hpp"
#include "mps/ppe.hpp"
#include "mps/solver.hpp"
#include "test_helpers.hpp"

using namespace greenmps;

namespace {
struct PpeFixture {
  CaseConfig config = test::tankCase(0.1, 0.04, 0.06, 0.005);
  Particles<2> p = buildParticles(config);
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
// Aggregates of 4 × 4 lattice cells (side 0.02 m at l0 = 5 mm), as the solver builds them:
// aggregate_of per row, the rows of each aggregate contiguously, where each begins. `cells`
// (when given) fixes the aggregate of each cell key, as a kept operator does: rows in a cell
// it does not list go to no aggregate (index cells->size()).
struct Aggregation {
  std::vector<std::int32_t> of, members;
  std::vector<std::uint32_t> start;
  std::map<long, std::int32_t> cell;  // cell key -> aggregate
};
Aggregation latticeAggregates(const Particles<2>& p, const std::vector<std::int32_t>& particle_of,
                              const std::map<long, std::int32_t>* cells = nullptr) {
  Aggregation g;
  std::vector<std::pair<long, std::int32_t>> keys;
  for (std::size_t k = 0; k < particle_of.size(); ++k) {
    const auto& x = p.position[particle_of[k]];
    keys.emplace_back(static_cast<long>(std::floor(x[0] / 0.02) + 100) * 100000 +
                          static_cast<long>(std::floor(x[1] / 0.02) + 100),
                      static_cast<std::int32_t>(k));
  }
  g.of.resize(particle_of.size());
  if (cells != nullptr) {
    const auto none = static_cast<std::int32_t>(cells->size());
    std::vector<std::vector<std::int32_t>> rows(cells->size());
    for (const auto& [key, k] : keys) {
      const auto it = cells->find(key);
      g.of[k] = it == cells->end() ? none : it->second;
      if (it != cells->end()) rows[it->second].push_back(k);
    }
    g.start.push_back(0);
    for (auto& r : rows) {
      std::sort(r.begin(), r.end());
      g.members.insert(g.members.end(), r.begin(), r.end());
      g.start.push_back(static_cast<std::uint32_t>(g.members.size()));
    }
    g.cell = *cells;
    return g;
  }
  std::sort(keys.begin(), keys.end());
  g.start.push_back(0);
  for (std::size_t m = 0; m < keys.size(); ++m) {
    if (m > 0 && keys[m].first != keys[m - 1].first)
      g.start.push_back(static_cast<std::uint32_t>(m));
    g.of[keys[m].second] = static_cast<std::int32_t>(g.start.size() - 1);
    g.cell[keys[m].first] = static_cast<std::int32_t>(g.start.size() - 1);
    g.members.push_back(keys[m].second);
  }
  g.start.push_back(static_cast<std::uint32_t>(keys.size()));
  return g;
}
}  // namespace

TEST(Ppe, TwoLevelPreconditionerGivesTheSameSolutionInFewerIterations) {
  // The coarse correction must not change the solution (same system, same tolerance), only
  // the iteration count: Jacobi needs ~√κ iterations for the smooth error modes.
  CaseConfig config = test::tankCase(0.3, 0.12, 0.15, 0.005);
  config.method.ppe_preconditioner = PpePreconditioner::two_level;
  Particles<2> p = buildParticles(config);
  MpsSolver<2> solver{solverSetup<2>(config)};
  solver.initialize(p);
  solver.step(p, 1e-4);
  const CsrMatrix& a = solver.lastMatrix();
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> b(a.rows);
  for (auto& v : b) v = n(rng);
  std::vector<std::int32_t> unknown_of, particle_of;
  numberUnknowns(p, unknown_of, particle_of);
  ASSERT_EQ(particle_of.size(), a.rows);
  const Aggregation g = latticeAggregates(p, particle_of);
  const auto& agg = g.of;
  const auto& members = g.members;
  const auto& start = g.start;
  CoarseCorrection coarse;
  coarse.setup(a, agg, members, start);
  ASSERT_TRUE(coarse.ready());

  CgWorkspace w;
  std::vector<double> x_jacobi(a.rows, 0.0), x_two(a.rows, 0.0);
  const CgResult rj = solveCg(a, b, x_jacobi, 1e-10, 5000, PpePreconditioner::jacobi, w);
  const CgResult rt = solveCg(a, b, x_two, 1e-10, 5000, PpePreconditioner::two_level, w, &coarse);
  ASSERT_TRUE(rj.converged);
  ASSERT_TRUE(rt.converged);
  EXPECT_LT(rt.iterations, rj.iterations / 2);
  double diff = 0.0, norm = 0.0;
  for (std::size_t i = 0; i < a.rows; ++i) {
    diff += (x_two[i] - x_jacobi[i]) * (x_two[i] - x_jacobi[i]);
    norm += x_jacobi[i] * x_jacobi[i];
  }
  // Both within κ · 1e-10 of the exact solution (κ < 5000): they agree to 1e-6.
  EXPECT_LT(std::sqrt(diff / norm), 1e-6);

  // The ordering is kept while the coarse pattern stays: a correction set up before on another
  // aggregation (pattern change: new analysis) and on halved values (same pattern: kept
  // analysis) gives, set up on A, exactly what the fresh one gives.
  std::vector<std::int32_t> chunk_of(a.rows), chunk_members(a.rows);
  std::vector<std::uint32_t> chunk_start;
  for (std::size_t k = 0; k < a.rows; ++k) {
    chunk_of[k] = static_cast<std::int32_t>(k / 7);
    chunk_members[k] = static_cast<std::int32_t>(k);
    if (k % 7 == 0) chunk_start.push_back(static_cast<std::uint32_t>(k));
  }
  chunk_start.push_back(static_cast<std::uint32_t>(a.rows));
  CsrMatrix halved = a;
  for (auto& v : halved.val) v *= 0.5f;
  for (auto& v : halved.diag) v *= 0.5;
  CoarseCorrection reused;
  reused.setup(a, chunk_of, chunk_members, chunk_start);
  ASSERT_TRUE(reused.ready());
  reused.setup(halved, agg, members, start);
  reused.setup(a, agg, members, start);
  std::vector<double> z_fresh(a.rows, 0.0), z_reused(a.rows, 0.0);
  coarse.addTo(b, z_fresh);
  reused.addTo(b, z_reused);
  EXPECT_EQ(z_fresh, z_reused);
}

// A coarse operator kept from an earlier step (method.ppe_coarse_reuse) preconditions a later
// matrix: the particles have moved, the rows have changed, some rows are in no aggregate. The
// preconditioner D⁻¹ + Rᵀ A_c⁻¹ R is SPD for any R and SPD A_c, so CG must still reach the same
// solution as Jacobi (both to 1e-10, κ < 5000: agreement to 1e-6), even with an operator 60
// steps old and 50 rows left out, and in fewer iterations than Jacobi. Ten steps old (the
// default reuse), it must cost at most 2 iterations more than a fresh operator. A saved and
// restored operator (the checkpoint's) gives the kept one's correction bit for bit.
TEST(Ppe, AKeptCoarseOperatorStillConvergesToTheSameSolution) {
  CaseConfig config = test::tankCase(0.3, 0.12, 0.15, 0.005);
  config.fluids[0].shape.max = {0.15, 0.12};  // a dam break: the rows change from step to step
  config.method.ppe_preconditioner = PpePreconditioner::two_level;
  Particles<2> p = buildParticles(config);
  MpsSolver<2> solver{solverSetup<2>(config)};
  solver.initialize(p);
  const double dt = 5e-4;
  for (int s = 0; s < 20; ++s) solver.step(p, dt);  // the column is collapsing
  std::vector<std::int32_t> unknown_of, particle_of;
  numberUnknowns(p, unknown_of, particle_of);
  const Aggregation first = latticeAggregates(p, particle_of);
  CoarseCorrection kept;
  kept.setup(solver.lastMatrix(), first.of, first.members, first.start);
  ASSERT_TRUE(kept.ready());
  ASSERT_EQ(kept.aggregates(), first.start.size() - 1);
  const auto none = static_cast<std::int32_t>(kept.aggregates());
  std::mt19937 rng(12);
  std::normal_distribution<double> n(0.0, 1.0);
  CgWorkspace w;

  // The later matrix's rows, by the kept cells; `left_out` more rows in no aggregate.
  struct Result {
    CgResult jacobi, kept, fresh;
    double difference = 0.0;  // ‖x_kept − x_jacobi‖ / ‖x_jacobi‖
  };
  auto solveLater = [&](std::size_t left_out) {
    const CsrMatrix& a = solver.lastMatrix();
    numberUnknowns(p, unknown_of, particle_of);
    EXPECT_EQ(particle_of.size(), a.rows);
    Aggregation later = latticeAggregates(p, particle_of, &first.cell);
    for (std::size_t k = 0; k < left_out; ++k) later.of[k] = none;
    std::vector<std::int32_t> members;
    std::vector<std::uint32_t> start{0};
    for (std::uint32_t c = 0; c + 1 < later.start.size(); ++c) {
      for (std::uint32_t m = later.start[c]; m < later.start[c + 1]; ++m)
        if (later.of[later.members[m]] != none) members.push_back(later.members[m]);
      start.push_back(static_cast<std::uint32_t>(members.size()));
    }
    kept.reassign(later.of, members, start);
    const Aggregation now = latticeAggregates(p, particle_of);
    CoarseCorrection fresh;
    fresh.setup(a, now.of, now.members, now.start);
    std::vector<double> b(a.rows);
    for (auto& v : b) v = n(rng);
    std::vector<double> x_jacobi(a.rows, 0.0), x_kept(a.rows, 0.0), x_fresh(a.rows, 0.0);
    Result r;
    r.jacobi = solveCg(a, b, x_jacobi, 1e-10, 5000, PpePreconditioner::jacobi, w);
    r.kept = solveCg(a, b, x_kept, 1e-10, 5000, PpePreconditioner::two_level, w, &kept);
    r.fresh = solveCg(a, b, x_fresh, 1e-10, 5000, PpePreconditioner::two_level, w, &fresh);
    double diff = 0.0, norm = 0.0;
    for (std::size_t i = 0; i < a.rows; ++i) {
      diff += (x_kept[i] - x_jacobi[i]) * (x_kept[i] - x_jacobi[i]);
      norm += x_jacobi[i] * x_jacobi[i];
    }
    r.difference = std::sqrt(diff / norm);
    return r;
  };

  for (int s = 0; s < 10; ++s) solver.step(p, dt);
  const Result ten = solveLater(0);
  ASSERT_TRUE(ten.kept.converged && ten.fresh.converged);
  EXPECT_LE(ten.kept.iterations, ten.fresh.iterations + 2);
  EXPECT_LT(ten.difference, 1e-6);

  for (int s = 0; s < 50; ++s) solver.step(p, dt);
  const Result sixty = solveLater(50);
  ASSERT_TRUE(sixty.jacobi.converged);
  ASSERT_TRUE(sixty.kept.converged);
  EXPECT_LT(sixty.kept.iterations, sixty.jacobi.iterations);
  EXPECT_LT(sixty.difference, 1e-6);
  EXPECT_THROW(kept.reassign(std::vector<std::int32_t>(3, 0), std::vector<std::int32_t>{0, 1, 2},
                             std::vector<std::uint32_t>{0, 3}),
               std::logic_error);

  std::vector<std::int32_t> outer, inner;
  std::vector<double> values;
  kept.saveOperator(outer, inner, values);
  CoarseCorrection restored;
  restored.restoreOperator(outer, inner, values);
  ASSERT_TRUE(restored.ready());
  numberUnknowns(p, unknown_of, particle_of);
  Aggregation later = latticeAggregates(p, particle_of, &first.cell);
  restored.reassign(later.of, later.members, later.start);
  kept.reassign(later.of, later.members, later.start);
  const std::size_t rows = solver.lastMatrix().rows;
  std::vector<double> r(rows), z_kept(rows, 0.0), z_restored(rows, 0.0);
  for (auto& v : r) v = n(rng);
  kept.addTo(r, z_kept);
  restored.addTo(r, z_restored);
  EXPECT_EQ(z_kept, z_restored);
  std::size_t outside = 0;  // rows in cells that had no unknown at the setup
  for (std::size_t k = 0; k < rows; ++k) {
    if (later.of[k] == none) {
      ++outside;
      EXPECT_EQ(z_kept[k], 0.0) << "row " << k << " is in no aggregate";
    }
  }
  EXPECT_GT(outside, 0u);
}

// method.wall_surface = WallSurface::pnd: the wall particle of a side wall at the water line has a
// pnd deficit (the fluid above it is missing) but a small centroid deviation (the wall goes on
// above it), so the fluid's NPCD test keeps it solved; the pnd test alone marks it surface.
TEST(FreeSurface, WaterLineWallParticleIsSurfaceOnlyWithThePndTest) {
  const double l0 = 0.005;
  CaseConfig config = test::tankCase(0.1, 0.04, 0.06, l0);
  Particles<2> p = buildParticles(config);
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

// method.negative_pressure = NegativePressure::clip: the same step gives max(P, 0) of the unclipped
// solve (both start from rest, so both solve the same system), and the unclipped one does have
// negative pressures, so the check can fail.
TEST(Solver, ClippedPressuresAreTheSolvedOnesAboveZero) {
  CaseConfig config = test::tankCase(0.1, 0.04, 0.06, 0.005);
  Particles<2> kept = buildParticles(config);
  Particles<2> clipped = kept;
  MpsSolver<2> keep_solver{solverSetup<2>(config)};
  config.method.negative_pressure = NegativePressure::clip;
  MpsSolver<2> clip_solver{solverSetup<2>(config)};
  keep_solver.initialize(kept);
  clip_solver.initialize(clipped);
  keep_solver.step(kept, 1e-4);
  clip_solver.step(clipped, 1e-4);
  std::size_t negative = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    if (kept.kind[i] == Kind::dummy) continue;
    negative += kept.pressure[i] < 0.0;
    EXPECT_EQ(clipped.pressure[i], std::max(kept.pressure[i], 0.0)) << i;
  }
  EXPECT_GT(negative, 0u);
}

// method.shifting = Shifting::fixed: shifting is the last thing a step does, so a step with it and
// one without differ by the shifts alone, and those are −A l0² ⟨∇C⟩ at the unshifted
// positions (none within r_e,small of a free-surface particle; the 0.2 l0 cap is not reached
// here). Still water with one interior particle moved by 0.1 l0: it is shifted back towards
// its node and its neighbours make room; particles farther away, whose neighbourhood is a
// full lattice (walls and dummies complete it), are not shifted.
TEST(Solver, FixedShiftingMovesParticlesDownTheConcentrationGradient) {
  CaseConfig config = test::tankCase(0.1, 0.04, 0.06, 0.005);
  Particles<2> plain = buildParticles(config);
  std::size_t moved = plain.size();
  for (std::size_t i = 0; i < plain.size(); ++i)
    if (plain.kind[i] == Kind::fluid && (plain.position[i] - Vec<2>(0.0525, 0.0225)).norm() < 1e-9)
      moved = i;
  ASSERT_LT(moved, plain.size());
  plain.position[moved][0] += 0.1 * 0.005;
  const std::int32_t moved_id = plain.id[moved];
  Particles<2> shifted = plain;
  MpsSolver<2> plain_solver{solverSetup<2>(config)};
  config.method.shifting = Shifting::fixed;
  config.method.shifting_coefficient = 0.05;
  MpsSolver<2> shift_solver{solverSetup<2>(config)};
  plain_solver.initialize(plain);
  shift_solver.initialize(shifted);
  plain_solver.step(plain, 1e-4);
  shift_solver.step(shifted, 1e-4);
  // The solvers sort by cell, the same way: find the moved particle by its id.
  moved = static_cast<std::size_t>(std::find(plain.id.begin(), plain.id.end(), moved_id) -
                                   plain.id.begin());
  ASSERT_LT(moved, plain.size());
  const double l0 = 0.005;
  const double re = 2.1 * l0;
  std::size_t shifted_count = 0;
  for (std::size_t i = 0; i < plain.size(); ++i) {
    ASSERT_EQ(plain.id[i], shifted.id[i]);
    const Vec<2> s = shifted.position[i] - plain.position[i];
    if (plain.kind[i] != Kind::fluid) {
      EXPECT_EQ(s.norm(), 0.0);
      continue;
    }
    Vec<2> expected =
        -0.05 * l0 * l0 *
        concentrationGradientAt(plain, plain_solver.neighbours(), i, re, plain_solver.small().pnd0);
    bool near_surface = false;
    for (std::size_t j = 0; j < plain.size(); ++j)
      near_surface = near_surface || (plain.kind[j] == Kind::fluid && plain.surface[j] != 0 &&
                                      (plain.position[j] - plain.position[i]).norm() < re);
    if (near_surface) expected.setZero();
    EXPECT_LT((s - expected).norm(), 1e-15) << "particle " << i;
    if (s.norm() > 1e-6 * l0) ++shifted_count;
    // Far from the moved particle only the one step's compression under gravity (~1e-7 l0)
    // disturbs the lattice: shifts of ~1e-6 l0, against ~1e-3 l0 next to it.
    if ((plain.position[i] - plain.position[moved]).norm() > 2.2 * re) {
      EXPECT_LT(s.norm(), 1e-5 * l0) << "particle " << i << " at " << plain.position[i].transpose();
    }
  }
  const Vec<2> back = shifted.position[moved] - plain.position[moved];
  // Back towards its node (measured: 0.0098 l0 with A = 0.05), not past it.
  EXPECT_LT(back[0], -0.005 * l0);
  EXPECT_GT(back[0], -0.1 * l0);
  EXPECT_GT(shifted_count, 1u);  // its neighbours make room as well
}

namespace {
/// A small dam break (water 0.1 m x 0.1 m in the corner of a 0.2 m tank, l0 = 5 mm): enough
/// motion in 200 steps of 0.5 ms for the lists to be rebuilt, and the particles resorted,
/// several times.
CaseConfig smallDamBreak(ParticleOrder order) {
  CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.005);
  c.fluids[0].shape.max = {0.1, 0.1};
  c.method.particle_order = order;
  return c;
}
constexpr double kDamBreakDt = 5e-4;
// The small dam break with the two-level preconditioner keeping its coarse operator `reuse`
// steps.
CaseConfig twoLevelDamBreak(int reuse) {
  CaseConfig c = smallDamBreak(ParticleOrder::cell);
  c.method.ppe_preconditioner = PpePreconditioner::two_level;
  c.method.ppe_coarse_reuse = reuse;
  return c;
}
/// Two cases run side by side from their own initial state: the comparisons of a method
/// choice against its alternative below.
struct SideBySide {
  SideBySide(const CaseConfig& first, const CaseConfig& second)
      : a(buildParticles(first)),
        b(buildParticles(second)),
        solver_a{solverSetup<2>(first)},
        solver_b{solverSetup<2>(second)} {
    solver_a.initialize(a);
    solver_b.initialize(b);
  }
  /// One step of each; their step reports.
  std::pair<StepInfo, StepInfo> step(double dt) {
    return {solver_a.step(a, dt), solver_b.step(b, dt)};
  }
  Particles<2> a, b;
  MpsSolver<2> solver_a, solver_b;
};
}  // namespace

// Sorting by cell changes which particle sits where in memory, so the order of the terms of
// every sum, and nothing else: particle by particle (matched by id) the state agrees with the
// unsorted run's to the PPE tolerance. Both solve every PPE to ‖r‖/‖b‖ < 1e-8; the pressure
// error that allows is below cond(A) 1e-8 relative, so 1e-6 of the largest pressure (and
// 1e-9 m in position, which moves by Δt² ∇P/ρ with that pressure difference) is the bound.
// Dummy pressures are compared too: the mirror table must follow the permutation.
TEST(Solver, CellOrderChangesOnlyTheRounding) {
  SideBySide run(smallDamBreak(ParticleOrder::cell), smallDamBreak(ParticleOrder::input));
  for (int s = 0; s < 200; ++s) run.step(kDamBreakDt);
  const Particles<2>& sorted = run.a;
  const Particles<2>& kept = run.b;
  ASSERT_GT(run.solver_a.neighbours().builds(), 3);
  std::size_t moved = 0;  // particles not at their input index: the sort did something
  double p_max = 0.0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    ASSERT_EQ(kept.id[i], static_cast<std::int32_t>(i));
    moved += sorted.id[i] != static_cast<std::int32_t>(i);
    p_max = std::max(p_max, std::abs(kept.pressure[i]));
  }
  EXPECT_GT(moved, kept.size() / 2);
  ASSERT_GT(p_max, 100.0);  // ~ρ g H = 981 Pa
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    const auto i = static_cast<std::size_t>(sorted.id[k]);
    EXPECT_EQ(sorted.kind[k], kept.kind[i]);
    EXPECT_EQ(sorted.body[k], kept.body[i]);
    EXPECT_LT((sorted.position[k] - kept.position[i]).norm(), 1e-9) << "id " << i;
    EXPECT_LT(std::abs(sorted.pressure[k] - kept.pressure[i]), 1e-6 * p_max) << "id " << i;
  }
}

// CG's extrapolated initial guess (2Pⁿ − Pⁿ⁻¹) starts closer to the answer than Pⁿ: fewer
// iterations to the same relative residual ‖r‖ ≤ 1e-8 ‖b‖. CG reaches that tolerance from any
// start, so what tells a good guess from a bad one is the iteration count: over these 200
// steps 4 107 against 4 327 (−5.1 %), and the test asks for at least 2 % fewer (a sign error,
// 2Pⁿ + Pⁿ⁻¹, or a field left unsorted starts further off than Pⁿ and costs more). The two
// runs stop at different points inside the tolerance's ball, so they differ at its level,
// not the rounding's: the error of P is at most κ · 1e-8 relative per step (κ < 5 000, Ppe
// tests), within the bounds 1e-5 of the largest pressure and 1e-5 l0 after 200 steps
// (measured: 1.2e-6 l0 at most). The previous pressure is checked to follow the particles
// through the sorts.
TEST(Solver, ExtrapolatedGuessSavesIterationsAndKeepsTheSolution) {
  CaseConfig plain_case = twoLevelDamBreak(4);
  CaseConfig trend_case = plain_case;
  plain_case.method.ppe_initial_guess = PpeInitialGuess::previous;
  trend_case.method.ppe_initial_guess = PpeInitialGuess::extrapolated;
  SideBySide run(plain_case, trend_case);
  const Particles<2>& plain = run.a;
  const Particles<2>& trend = run.b;
  long plain_iterations = 0, trend_iterations = 0;
  std::vector<double> before(trend.size());  // by id: the pressures before the last step
  for (int s = 0; s < 200; ++s) {
    if (s == 199)
      for (std::size_t k = 0; k < trend.size(); ++k)
        before[static_cast<std::size_t>(trend.id[k])] = trend.pressure[k];
    const auto [a, b] = run.step(kDamBreakDt);
    ASSERT_TRUE(a.ppe_converged && b.ppe_converged) << "step " << s;
    plain_iterations += a.ppe_iterations;
    trend_iterations += b.ppe_iterations;
  }
  EXPECT_LT(static_cast<double>(trend_iterations), 0.98 * static_cast<double>(plain_iterations));
  double p_max = 0.0;
  for (double v : plain.pressure) p_max = std::max(p_max, std::abs(v));
  ASSERT_GT(p_max, 100.0);
  std::vector<std::size_t> at(plain.size());
  for (std::size_t k = 0; k < plain.size(); ++k) at[static_cast<std::size_t>(plain.id[k])] = k;
  for (std::size_t k = 0; k < trend.size(); ++k) {
    const std::size_t m = at[static_cast<std::size_t>(trend.id[k])];
    EXPECT_LT((trend.position[k] - plain.position[m]).norm(), 1e-5 * plain_case.particles.spacing)
        << "id " << trend.id[k];
    EXPECT_LT(std::abs(trend.pressure[k] - plain.pressure[m]), 1e-5 * p_max)
        << "id " << trend.id[k];
    // pressure_previous follows the particle through the sorts: it is last step's pressure.
    EXPECT_EQ(trend.pressure_previous[k],
              static_cast<float>(before[static_cast<std::size_t>(trend.id[k])]));
  }
  std::printf("[ info     ] CG iterations over 200 steps: %ld with Pn, %ld extrapolated\n",
              plain_iterations, trend_iterations);
}

// restore() at the list positions of an earlier solver continues its run bit for bit: the
// same lists, the same rebuild steps, so the same sorts (what --resume relies on).
// With the coarse operator kept for ppe_coarse_reuse steps, restore() also takes the one the
// earlier solver holds (coarseState(), in the checkpoint); a solver restored without it sets
// up its own at the first step and then differs in the rounding.
TEST(Solver, RestoreAtTheListOriginContinuesBitForBit) {
  const CaseConfig c = twoLevelDamBreak(10);
  Particles<2> a = buildParticles(c);
  MpsSolver<2> through{solverSetup<2>(c)};
  through.initialize(a);
  for (int s = 0; s < 125; ++s) through.step(a, kDamBreakDt);
  Particles<2> b = a;
  Particles<2> d = a;
  const std::vector<Vec<2>> origin = through.neighbours().origin();
  const CoarseOperatorState coarse = through.coarseState();
  ASSERT_GT(coarse.age, 1);  // in the middle of a reuse: the next steps do not set up
  ASSERT_LT(coarse.age, c.method.ppe_coarse_reuse);
  MpsSolver<2> resumed{solverSetup<2>(c)};
  resumed.restore(b, through.time(), origin, &coarse);
  MpsSolver<2> without{solverSetup<2>(c)};
  without.restore(d, through.time(), origin);
  for (Particles<2>* q : {&b, &d}) {
    q->pnd = a.pnd;  // as the run loop does: the checkpoint's pnd and surface flags
    q->surface = a.surface;
  }
  const long builds_before = through.neighbours().builds();
  for (int s = 0; s < 80; ++s) {
    through.step(a, kDamBreakDt);
    resumed.step(b, kDamBreakDt);
    without.step(d, kDamBreakDt);
  }
  ASSERT_GT(through.neighbours().builds(), builds_before);  // it did resort in between
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.pressure, b.pressure);
  EXPECT_NE(a.pressure, d.pressure);
  EXPECT_THROW(resumed.restore(b, 0.0, std::vector<Vec<2>>(3)), std::invalid_argument);
  // A coarse state whose table does not match its grid would make the next step read outside
  // the table: restore() refuses it.
  CoarseOperatorState bad = through.coarseState();
  bad.dims = {1000000, 1000000};
  EXPECT_THROW(resumed.restore(b, 0.0, origin, &bad), std::invalid_argument);
}

// A setup on a sparse coarse grid (unknowns far apart: sorted, not counted) is not reused,
// and its state carries no cell table: the table of an earlier, dense setup would name
// aggregates the new operator lacks, and a checkpoint holding it would be refused.
TEST(Solver, ASparseCoarseSetupLeavesNoStaleTable) {
  const CaseConfig c = twoLevelDamBreak(4);
  Particles<2> p = buildParticles(c);
  MpsSolver<2> solver{solverSetup<2>(c)};
  solver.initialize(p);
  for (int s = 0; s < 5; ++s) solver.step(p, kDamBreakDt);
  const CoarseOperatorState dense = solver.coarseState();
  ASSERT_GT(dense.age, 0);
  ASSERT_FALSE(dense.table.empty());
  // Only a block of fluid stays, and a copy of it goes 100 m away (their interiors still have
  // unknowns): the grid of 4 l0 cells over them is far larger than 4 × the unknowns.
  Particles<2> q;
  for (const double shift : {0.0, 100.0}) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.kind[i] != Kind::fluid) continue;
      if (p.position[i][0] > 0.05 || p.position[i][1] > 0.05) continue;
      q.add(p.position[i] + Vec<2>(shift, 0.0), Kind::fluid, -1);
    }
  }
  q.owned = q.size();
  solver.restore(q, solver.time(), q.position);
  // The dense operator serves out its 4 steps (the far rows in no aggregate), then the setup
  // on the sparse grid, which marks itself to be set up again next step.
  CoarseOperatorState sparse;
  for (int s = 0; s <= c.method.ppe_coarse_reuse; ++s) {
    const int before = solver.coarseState().age;
    solver.step(q, kDamBreakDt);
    sparse = solver.coarseState();
    if (before >= c.method.ppe_coarse_reuse) break;  // this step set up a new operator
  }
  ASSERT_EQ(sparse.age, c.method.ppe_coarse_reuse);  // sparse: not to be reused
  EXPECT_TRUE(sparse.table.empty());
  EXPECT_EQ(coarseStateProblem(sparse, 2), "");
  MpsSolver<2> resumed{solverSetup<2>(c)};
  Particles<2> r = q;
  EXPECT_NO_THROW(resumed.restore(r, solver.time(), solver.neighbours().origin(), &sparse));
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
  Particles<2> p = buildParticles(c);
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

// The solver takes pnd0 and λ0 from the lattice the fluid starts on: with the hexagonal rows
// those of the rows (fluidLatticeConstants), not the square lattice's.
TEST(Solver, TakesTheConstantsOfTheFluidsPacking) {
  CaseConfig c = test::tankCase(0.5, 0.12, 0.2, 0.004);
  const MpsSolver<2> square{solverSetup<2>(c)};
  EXPECT_EQ(square.small().pnd0, latticeConstants<2>(2.1 * 0.004, 0.004).pnd0);
  c.particles.packing = "hexagonal";
  const MpsSolver<2> rows{solverSetup<2>(c)};
  EXPECT_EQ(rows.small().pnd0, fluidLatticeConstants(c, 2.1 * 0.004).pnd0);
  EXPECT_EQ(rows.large().lambda0, fluidLatticeConstants(c, 4.0 * 0.004).lambda0);
  EXPECT_NEAR(rows.small().pnd0, 6.4014, 5e-5);  // not the square lattice's 6.5397
}
