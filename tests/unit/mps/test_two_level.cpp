// The two-level preconditioner: its coarse correction (CoarseCorrection) on cell aggregates as
// two_level.cpp forms them, the same solution in fewer iterations, a kept operator reused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "../test_helpers.hpp"
#include "case/geometry.hpp"
#include "mps/ppe.hpp"
#include "mps/solver.hpp"

using namespace greenmps;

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
  Particles<2> p = buildParticles<2>(config);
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
  Particles<2> p = buildParticles<2>(config);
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
