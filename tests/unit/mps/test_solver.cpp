// The solver's step (mps/solver.hpp): clipped pressures, fixed shifting, cell order, the
// extrapolated guess, restore() bit for bit, the coarse state, the fluid's lattice constants.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <utility>
#include <vector>

#include "../test_helpers.hpp"
#include "case/geometry.hpp"
#include "mps/kernel.hpp"
#include "mps/operators.hpp"
#include "mps/solver.hpp"

using namespace greenmps;

// method.negative_pressure = NegativePressure::clip: the same step gives max(P, 0) of the unclipped
// solve (both start from rest, so both solve the same system), and the unclipped one does have
// negative pressures, so the check can fail.
TEST(Solver, ClippedPressuresAreTheSolvedOnesAboveZero) {
  CaseConfig config = test::tankCase(0.1, 0.04, 0.06, 0.005);
  Particles<2> kept = buildParticles<2>(config);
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
  Particles<2> plain = buildParticles<2>(config);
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
      : a(buildParticles<2>(first)),
        b(buildParticles<2>(second)),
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
  Particles<2> a = buildParticles<2>(c);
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
  Particles<2> p = buildParticles<2>(c);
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
