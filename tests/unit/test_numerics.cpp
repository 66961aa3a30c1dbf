// Kernel constants, neighbour search, operators and free-surface detection against
// lattice sums, brute force and analytic fields.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <set>

#include "case/geometry.hpp"
#include "mps/kernel.hpp"
#include "mps/neighbors.hpp"
#include "mps/operators.hpp"
#include "mps/parallel.hpp"
#include "test_helpers.hpp"

using namespace greenmps;

// SPEC §2 check values (4 decimals given there; the sums are exact, so 1e-4 is the
// precision of the quoted numbers, not a loosened tolerance).
// The balanced split of the parallel loops: the bounds always cover [0, n) in order, and
// the weights move to the measured speeds. A thread that took twice as long for the same
// items ends with a third of them (2:1 speeds), within 1 % after 20 runs (the step halves
// the distance each run).
TEST(Parallel, LoopBalanceFollowsTheThreadsSpeeds) {
  detail::LoopBalance balance;
  std::array<std::size_t, detail::LoopBalance::kMaxThreads + 1> bound{};
  std::array<double, detail::LoopBalance::kMaxThreads> seconds{};
  balance.split(1001, 2, bound);
  EXPECT_EQ(bound[0], 0u);
  EXPECT_EQ(bound[1], 501u);  // even at first (500.5 rounded)
  EXPECT_EQ(bound[2], 1001u);
  for (int run = 0; run < 20; ++run) {
    balance.split(100000, 2, bound);
    // Thread 0 does an item in 2 µs, thread 1 in 1 µs.
    seconds[0] = 2e-6 * static_cast<double>(bound[1] - bound[0]);
    seconds[1] = 1e-6 * static_cast<double>(bound[2] - bound[1]);
    balance.learn(bound, seconds);
  }
  EXPECT_NEAR(balance.weight[0], 1.0 / 3.0, 0.01);
  EXPECT_NEAR(balance.weight[0] + balance.weight[1], 1.0, 1e-12);
  // A run too short to measure teaches nothing.
  const double before = balance.weight[0];
  seconds[0] = 1e-7;
  balance.learn(bound, seconds);
  EXPECT_EQ(balance.weight[0], before);
  // Three threads, one of them stalled: it keeps a floor share, the bounds stay ordered.
  for (int run = 0; run < 20; ++run) {
    balance.split(9000, 3, bound);
    for (int t = 0; t < 3; ++t)
      seconds[t] = (t == 1 ? 1e-3 : 1e-7) * static_cast<double>(bound[t + 1] - bound[t]);
    balance.learn(bound, seconds);
  }
  balance.split(9000, 3, bound);
  EXPECT_GE(balance.weight[1], 0.2 / 3.0);  // at least a fifth of an even share
  EXPECT_LE(bound[1], bound[2]);
  EXPECT_EQ(bound[3], 9000u);
}

// Every item is visited once by balancedRanges for uneven shares (set by hand: in a release
// build the loops below are too short for the split to learn from them; in a sanitizer
// build they may learn, after the run), on 2 and 3 threads.
TEST(Parallel, BalancedRangesVisitEveryItemOnceForUnevenShares) {
  const int threads = threadCount();
  for (int team : {2, 3}) {
    setThreadCount(team);
    detail::LoopBalance balance;
    balance.threads = team;
    balance.weight.fill(0.0);
    if (team == 2) {
      balance.weight[0] = 0.9;
      balance.weight[1] = 0.1;
    } else {
      balance.weight[0] = 0.2 / 3.0;  // the floor share
      balance.weight[1] = 0.5;
      balance.weight[2] = 1.0 - 0.5 - 0.2 / 3.0;
    }
    for (std::size_t n : {std::size_t{5000}, std::size_t{12345}, std::size_t{100000}}) {
      std::vector<int> visits(n, 0);
      std::vector<int> by(n, -1);
      // The call may learn (in a slow build): compare with the share it ran with.
      const double share = balance.weight[0];
      detail::balancedRanges(balance, n, [&](int t, std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
          ++visits[i];
          by[i] = t;
        }
      });
      EXPECT_EQ(std::count(visits.begin(), visits.end(), 1), static_cast<long>(n)) << team;
      if (omp_get_max_threads() == team) {  // the first thread got about its share
        const auto first = static_cast<double>(std::count(by.begin(), by.end(), 0));
        EXPECT_NEAR(first / static_cast<double>(n), share, 0.05) << team << " " << n;
      }
    }
  }
  setThreadCount(threads);
}

// Every item is visited once by the loops as they run, and the blocked sums are the same on
// 1 and 2 threads, bit for bit.
TEST(Parallel, LoopsVisitEveryItemOnceAndSumTheSameOnAnyThreadCount) {
  const int threads = threadCount();
  std::vector<double> x(50000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.37 * static_cast<double>(i));
  std::vector<double> sums;
  for (int t : {1, 2}) {
    setThreadCount(t);
    for (int run = 0; run < 5; ++run) {
      std::vector<int> visits(x.size(), 0);
      parallelFor(x.size(), [&](std::size_t i) { ++visits[i]; });
      EXPECT_EQ(std::count(visits.begin(), visits.end(), 1), static_cast<long>(x.size()));
      sums.push_back(deterministicSum(x.size(), [&](std::size_t i) { return x[i] * x[i]; }));
      EXPECT_EQ(parallelMax(x.size(), -1.0, [&](std::size_t i) { return x[i]; }),
                *std::max_element(x.begin(), x.end()));
    }
  }
  setThreadCount(threads);
  for (double s : sums) EXPECT_EQ(s, sums[0]);
}

TEST(Lattice, SmallRadiusMatchesSpec) {
  const auto c = latticeConstants<2>(2.1, 1.0);
  EXPECT_NEAR(c.pnd0, 6.5397, 1e-4);
  EXPECT_EQ(c.neighbours, 12);
  EXPECT_NEAR(c.lambda0, 1.3884, 1e-4);
}

TEST(Lattice, LargeRadiusMatchesSpec) {
  const auto c = latticeConstants<2>(4.0, 1.0);
  EXPECT_NEAR(c.pnd0, 35.6092, 1e-4);
  EXPECT_NEAR(c.lambda0, 3.7071, 1e-4);
}

// The higher-order Laplacian's sums. r_e = 2.1 l0 takes the 12 points at 1, √2 and 2 (4 of
// each): Σ 1/r = 4 + 4/√2 + 4/2 = 6 + 2√2 and Σ 1/r³ = 4 + 4/(2√2) + 4/8 = 4.5 + √2, in
// closed form. r_e = 4 l0 (44 points): the lattice sums of a separate script over
// |i|, |j| ≤ 6, 19.9023056975 and 7.3783393549 (to its 10 digits).
TEST(Lattice, InverseDistanceSumsMatchTheLattice) {
  const auto s = latticeConstants<2>(2.1, 1.0);
  EXPECT_NEAR(s.inverse_sum, 6.0 + 2.0 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(s.inverse_cube_sum, 4.5 + std::sqrt(2.0), 1e-12);
  const auto l = latticeConstants<2>(4.0, 1.0);
  EXPECT_EQ(l.neighbours, 44);
  EXPECT_NEAR(l.inverse_sum, 19.9023056975, 1e-9);
  EXPECT_NEAR(l.inverse_cube_sum, 7.3783393549, 1e-9);
  const auto m = latticeConstants<2>(4.0 * 0.003, 0.003);  // Σ 1/r ∝ 1/l0, Σ 1/r³ ∝ 1/l0³
  EXPECT_NEAR(m.inverse_sum * 0.003, l.inverse_sum, 1e-9);
  EXPECT_NEAR(m.inverse_cube_sum * 0.003 * 0.003 * 0.003, l.inverse_cube_sum, 1e-9);
}

// rowLatticeConstants: the square lattice as rows gives latticeConstants<2>'s sums, and hexagonal
// rows give the closed forms of their few neighbours inside r_e = 2.1 l0.
TEST(Lattice, RowsOfTheSquareLatticeGiveItsConstants) {
  for (const double re : {2.1, 3.1, 4.0}) {
    const auto square = latticeConstants<2>(re, 1.0);
    const auto rows = rowLatticeConstants(re, {1.0, 1.0, 0.0});
    EXPECT_EQ(rows.neighbours, square.neighbours) << re;
    EXPECT_NEAR(rows.pnd0, square.pnd0, 1e-12) << re;
    EXPECT_NEAR(rows.lambda0, square.lambda0, 1e-12) << re;
    EXPECT_NEAR(rows.inverse_sum, square.inverse_sum, 1e-12) << re;
    EXPECT_NEAR(rows.inverse_cube_sum, square.inverse_cube_sum, 1e-12) << re;
  }
}

TEST(Lattice, HexagonalRowsMatchTheirNeighboursInClosedForm) {
  const double re = 2.1;
  auto w = [re](double r) { return re / r - 1.0; };
  // The regular hexagonal lattice of the square lattice's density, a = (2/√3)^½ = 1.0746: six
  // neighbours at a and six at √3 a = 1.861 inside r_e (the next, at 2a = 2.149, outside).
  const double a = kHexagonalSpacing;
  const auto regular = rowLatticeConstants(re, {a, std::sqrt(3.0) / 2.0 * a, 0.5});
  EXPECT_EQ(regular.neighbours, 12);
  const double pnd0 = 6.0 * w(a) + 6.0 * w(std::sqrt(3.0) * a);
  EXPECT_NEAR(regular.pnd0, pnd0, 1e-12);
  EXPECT_NEAR(regular.lambda0,
              (6.0 * w(a) * a * a + 6.0 * w(std::sqrt(3.0) * a) * 3.0 * a * a) / pnd0, 1e-12);
  EXPECT_NEAR(regular.inverse_sum, 6.0 / a + 6.0 / (std::sqrt(3.0) * a), 1e-12);
  EXPECT_NEAR(a * a * std::sqrt(3.0) / 2.0, 1.0, 1e-15);  // one particle per l0²
  // The rows the hydrostatic case fits to its box (0.5 x 0.12 m at l0 = 4 mm: a = 0.5/116 m
  // = 1.0776 l0, h = 0.12/32 m = 0.9375 l0): two neighbours along the row at a, four at (a/2, h),
  // four at (3a/2, h) and two at (0, 2h); (2a, 0) and (a, 2h) lie outside.
  const double fa = 0.5 / 116 / 0.004, fh = 0.12 / 32 / 0.004;
  const auto fitted = rowLatticeConstants(re, {fa, fh, 0.5});
  EXPECT_EQ(fitted.neighbours, 12);
  const double r1 = fa, r2 = std::hypot(fa / 2, fh), r3 = std::hypot(1.5 * fa, fh), r4 = 2 * fh;
  EXPECT_NEAR(fitted.pnd0, 2 * w(r1) + 4 * w(r2) + 4 * w(r3) + 2 * w(r4), 1e-12);
  EXPECT_NEAR(fitted.pnd0, 6.4014, 5e-5);  // the value `greenmps check` prints for the case
}

TEST(Lattice, ScalesWithSpacing) {
  // pnd0 is dimensionless and λ0 scales with l0²: w depends only on r/r_e.
  const auto a = latticeConstants<2>(4.0, 1.0);
  const auto b = latticeConstants<2>(4.0 * 0.003, 0.003);
  EXPECT_NEAR(a.pnd0, b.pnd0, 1e-9);
  EXPECT_NEAR(a.lambda0 * 0.003 * 0.003, b.lambda0, 1e-15);
}

namespace {
template <int Dim>
std::set<std::pair<int, int>> bruteForcePairs(const Particles<Dim>& p, double h) {
  std::set<std::pair<int, int>> s;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind[i] == Kind::dummy) continue;
    for (std::size_t j = 0; j < p.size(); ++j)
      if (i != j && (p.position[j] - p.position[i]).squaredNorm() < h * h)
        s.insert({static_cast<int>(i), static_cast<int>(j)});
  }
  return s;
}
template <int Dim>
std::set<std::pair<int, int>> listPairs(const Particles<Dim>& p, const NeighborList<Dim>& nl) {
  std::set<std::pair<int, int>> s;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (const auto* j = nl.begin(i); j != nl.end(i); ++j) s.insert({static_cast<int>(i), *j});
  return s;
}

/// 1500 random points in 1 m x 0.5 m, every seventh a dummy (no row of its own).
Particles<2> randomPoints(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles<2> p;
  for (int k = 0; k < 1500; ++k)
    p.add(Vec<2>(u(rng), 0.5 * u(rng)), k % 7 == 0 ? Kind::dummy : Kind::fluid, -1);
  return p;
}
/// 1200 random points in 0.3 m x 0.3 m x 0.2 m, every fifth a dummy.
Particles<3> randomPoints3D(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles<3> p;
  for (int k = 0; k < 1200; ++k)
    p.add(Vec<3>(0.3 * u(rng), 0.3 * u(rng), 0.2 * u(rng)), k % 5 == 0 ? Kind::dummy : Kind::fluid,
          -1);
  return p;
}
}  // namespace

TEST(Neighbours, RandomPointsEqualBruteForce) {
  const Particles<2> p = randomPoints(42);
  NeighborList<2> nl(0.04, 0.01);
  nl.build(p);
  EXPECT_EQ(listPairs(p, nl), bruteForcePairs(p, 0.05));
  // Rows in strictly increasing index order (merged from the cells' runs): sums over a row
  // then do not depend on the grid the list was built on.
  for (std::size_t i = 0; i < p.size(); ++i)
    EXPECT_EQ(std::adjacent_find(nl.begin(i), nl.end(i), std::greater_equal<>()), nl.end(i))
        << "row " << i;
}

namespace {
/// p with its particles in `order` (order[k] goes to place k), every field.
template <int Dim>
Particles<Dim> permuted(Particles<Dim> p, const std::vector<std::int32_t>& order) {
  p.forEachField([&](const char*, auto& field) {
    auto copy = field;
    for (std::size_t k = 0; k < order.size(); ++k) field[k] = copy[order[k]];
  });
  return p;
}
}  // namespace

// Sorted by cell, a row's candidates are read as contiguous index ranges (no cell list, no
// merge): the lists must still hold exactly the brute-force pairs, in increasing order.
TEST(Neighbours, CellOrderedParticlesGiveTheBruteForcePairsInOrder) {
  const Particles<2> p = randomPoints(46);
  NeighborList<2> nl(0.04, 0.01, 0.021);
  std::vector<std::int32_t> order;
  EXPECT_TRUE(nl.cellOrder(p, order));  // random points: not in cell order
  std::vector<std::int32_t> sorted_order = order;
  std::sort(sorted_order.begin(), sorted_order.end());
  for (std::size_t k = 0; k < order.size(); ++k)
    ASSERT_EQ(sorted_order[k], static_cast<std::int32_t>(k)) << "not a permutation";
  const Particles<2> q = permuted(p, order);
  // The build on cellOrder()'s grid (what the solver does after sorting) and a build that
  // bins the permuted particles afresh give the same rows.
  nl.buildFromCellOrder(q);
  NeighborList<2> fresh(0.04, 0.01, 0.021);
  fresh.build(q);
  EXPECT_EQ(listPairs(q, nl), listPairs(q, fresh));
  EXPECT_EQ(listPairs(q, nl), bruteForcePairs(q, 0.05));
  // The grid is used once: a second buildFromCellOrder needs a new cellOrder().
  EXPECT_THROW(nl.buildFromCellOrder(q), std::logic_error);
  std::set<std::pair<int, int>> inner;
  const NeighborRows rows = nl.within(0.021);
  for (std::size_t i = 0; i < q.size(); ++i) {
    EXPECT_EQ(std::adjacent_find(nl.begin(i), nl.end(i), std::greater_equal<>()), nl.end(i))
        << "row " << i;
    for (const auto* j = rows.begin(i); j != rows.end(i); ++j) inner.insert({int(i), *j});
  }
  EXPECT_EQ(inner, bruteForcePairs(q, 0.031));
  // Already in cell order: the order is the identity.
  EXPECT_FALSE(nl.cellOrder(q, order));
  for (std::size_t k = 0; k < order.size(); ++k) ASSERT_EQ(order[k], static_cast<std::int32_t>(k));
}

TEST(Neighbours, CellOrderedParticlesGiveTheBruteForcePairsIn3D) {
  const Particles<3> p = randomPoints3D(47);
  NeighborList<3> nl(0.04, 0.01);
  std::vector<std::int32_t> order;
  nl.cellOrder(p, order);
  const Particles<3> q = permuted(p, order);
  nl.buildFromCellOrder(q);
  EXPECT_EQ(listPairs(q, nl), bruteForcePairs(q, 0.05));
  for (std::size_t i = 0; i < q.size(); ++i)
    EXPECT_EQ(std::adjacent_find(nl.begin(i), nl.end(i), std::greater_equal<>()), nl.end(i));
}

// A build at the positions of an earlier one (a checkpoint's origin()) is that build: the
// same rows, and the same answer to "stale?" for the positions that follow.
TEST(Neighbours, BuildAtAnEarlierOriginRepeatsThatBuild) {
  Particles<2> p = randomPoints(48);
  NeighborList<2> first(0.04, 0.01, 0.021);
  first.build(p);
  std::mt19937 rng(49);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& x : p.position) x += Vec<2>(0.002 * u(rng), 0.002 * u(rng));
  ASSERT_FALSE(first.stale(p));
  NeighborList<2> again(0.04, 0.01, 0.021);
  again.build(p, first.origin());
  EXPECT_EQ(again.origin(), first.origin());
  EXPECT_EQ(listPairs(p, again), listPairs(p, first));
  EXPECT_EQ(again.innerEntries(), first.innerEntries());
  EXPECT_FALSE(again.stale(p));
  p.position[7] += Vec<2>(0.011, 0.0);  // alone past the skin: both see it
  EXPECT_TRUE(first.stale(p));
  EXPECT_TRUE(again.stale(p));
}

// The inner list of the small-radius operators: every pair closer than inner cut-off + skin,
// in the full list's increasing order; within() hands it out only for radii it covers.
TEST(Neighbours, InnerRowsEqualBruteForceAndAreChosenByRadius) {
  Particles<2> p = randomPoints(44);
  std::mt19937 rng(45);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  NeighborList<2> nl(0.04, 0.01, 0.021);
  nl.build(p);
  const NeighborRows inner = nl.within(0.021);
  std::set<std::pair<int, int>> pairs;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (const auto* j = inner.begin(i); j != inner.end(i); ++j)
      pairs.insert({static_cast<int>(i), *j});
    EXPECT_EQ(std::adjacent_find(inner.begin(i), inner.end(i), std::greater_equal<>()),
              inner.end(i))
        << "row " << i;
  }
  EXPECT_EQ(pairs, bruteForcePairs(p, 0.031));  // inner cut-off + skin
  EXPECT_EQ(nl.innerEntries(), pairs.size());
  EXPECT_EQ(nl.within(0.015).index, inner.index);   // a smaller radius: still inner
  EXPECT_NE(nl.within(0.0211).index, inner.index);  // beyond it: the full list
  EXPECT_EQ(nl.within(0.04).begin(5), nl.begin(5));
  // After moving every particle by less than skin/2 (no rebuild), every pair now closer than
  // the inner cut-off is still in the inner rows.
  for (std::size_t i = 0; i < p.size(); ++i) p.position[i] += Vec<2>(0.0049 * u(rng), 0.0);
  EXPECT_FALSE(nl.update(p));
  for (const auto& [i, j] : bruteForcePairs(p, 0.021))
    EXPECT_TRUE(std::binary_search(inner.begin(i), inner.end(i), j)) << i << " " << j;
  // A small-radius operator gives the same sums, bit for bit, over either list.
  NeighborList<2> full(0.04, 0.01);
  full.build(p);
  std::vector<double> pnd_inner, pnd_full;
  computePnd(p, nl, 0.021, pnd_inner);
  computePnd(p, full, 0.021, pnd_full);
  EXPECT_EQ(pnd_inner, pnd_full);
}

// 3D: up to 125 cells of h/2, so up to 125 runs to merge per row.
TEST(Neighbours, RandomPointsEqualBruteForceIn3D) {
  const Particles<3> p = randomPoints3D(43);
  NeighborList<3> nl(0.04, 0.01);
  nl.build(p);
  EXPECT_EQ(listPairs(p, nl), bruteForcePairs(p, 0.05));
  std::size_t longest = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(std::adjacent_find(nl.begin(i), nl.end(i), std::greater_equal<>()), nl.end(i))
        << "row " << i;
    longest = std::max(longest, nl.rowSize(i));
  }
  EXPECT_GT(longest, 20u);  // rows long enough to span many cells
}

TEST(Neighbours, CellEdgeAndCutoffCases) {
  // Points exactly on cell edges (multiples of h from the box corner) and pairs just inside
  // and just outside the cut-off h: r < h is a neighbour, r = h is not.
  const double h = 0.1;
  Particles<2> p;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 3; ++j) p.add(Vec<2>(i * h, j * h), Kind::fluid, -1);
  p.add(Vec<2>(0.25, 0.0), Kind::fluid, -1);
  p.add(Vec<2>(0.25 + h * (1 - 1e-12), 0.0), Kind::fluid, -1);
  p.add(Vec<2>(0.25, 0.05), Kind::wall, 0);
  p.add(Vec<2>(0.25, 0.05 + h * (1 + 1e-12)), Kind::wall, 0);
  NeighborList<2> nl(0.08, 0.02);
  nl.build(p);
  EXPECT_EQ(listPairs(p, nl), bruteForcePairs(p, h));
}

// The candidate cells are clipped to the disc of radius h, line by line of cells: pairs at
// h (1 − 1e−9) in every direction, from points on and off the cell edges, must all be found,
// and those at h (1 + 1e−9) not (the margin of the clipping is 1e−7 h, far above the
// rounding of these coordinates, and the distance test itself decides).
TEST(Neighbours, ClippedCellsFindPairsJustInsideTheCutoffInEveryDirection) {
  const double h = 0.1;  // cutoff 0.08 + skin 0.02; cells of h/2 = 0.05
  Particles<2> p;
  int k = 0;
  for (const double x0 : {0.5, 0.525, 0.55 - 1e-15, 0.5371})
    for (const double y0 : {0.5, 0.55, 0.5123})
      for (int a = 0; a < 48; ++a) {
        const double theta = 2.0 * M_PI * (a + 0.5 * (k % 2)) / 48.0;
        // Pairs 0.15 m apart on a 24-wide grid: 3.6 m square, few enough cells that the grid
        // keeps cells of h/2 (and the pairs' neighbours are checked too).
        const int column = k % 24, row = k / 24;
        const Vec<2> c(x0 + 0.15 * column, y0 + 0.15 * row);
        ++k;
        const double r = (a % 2 == 0 ? 1.0 - 1e-9 : 1.0 + 1e-9) * h;
        p.add(c, Kind::fluid, -1);
        p.add(c + r * Vec<2>(std::cos(theta), std::sin(theta)), Kind::fluid, -1);
      }
  NeighborList<2> nl(0.08, 0.02);
  nl.build(p);
  const auto pairs = bruteForcePairs(p, h);
  EXPECT_EQ(listPairs(p, nl), pairs);
  EXPECT_GT(pairs.size(), 0u);
  // And the same after sorting by cell (the contiguous path).
  std::vector<std::int32_t> order;
  nl.cellOrder(p, order);
  const Particles<2> q = permuted(p, order);
  nl.build(q);
  EXPECT_EQ(listPairs(q, nl), bruteForcePairs(q, h));
}

TEST(Neighbours, FarFlungParticlesDoNotBlowUpTheGrid) {
  // A lattice plus particles 1e9 m and 1e300 m away on both axes: cells of side h would
  // need ~1e22 (and an overflowing number of) cells; the grid grows its cells instead and the
  // lists still equal brute force (the far particles have no neighbours).
  Particles<2> p = test::fluidBlock(30, 30, 0.01);
  p.add(Vec<2>(1e9, 1e9), Kind::fluid, -1);
  p.add(Vec<2>(-1e300, 1e300), Kind::fluid, -1);
  p.add(Vec<2>(1e9 + 0.005, 1e9), Kind::fluid, -1);  // a far pair: still found
  NeighborList<2> nl(0.04, 0.01);
  nl.build(p);
  EXPECT_EQ(listPairs(p, nl), bruteForcePairs(p, 0.05));
  // Rows in strictly increasing index order (merged from the cells' runs): sums over a row
  // then do not depend on the grid the list was built on.
  for (std::size_t i = 0; i < p.size(); ++i)
    EXPECT_EQ(std::adjacent_find(nl.begin(i), nl.end(i), std::greater_equal<>()), nl.end(i))
        << "row " << i;
}

// The rebuild criterion: relative displacements against the skin. Cells of the check are
// 0.04 m (the cut-off): the 0.1 m block spans 3 × 3 of them.
TEST(Neighbours, RebuildsWhenTwoParticlesMoveTheSkinAgainstEachOther) {
  Particles<2> p = test::fluidBlock(10, 10, 0.01);
  NeighborList<2> nl(0.04, 0.004);
  EXPECT_TRUE(nl.update(p));
  p.position[3][0] += 0.0035;  // one particle alone, 0.0035 < skin: no pair can be missed
  EXPECT_FALSE(nl.update(p));
  // The two largest displacements now sum to 0.0041 >= skin, but particle 3 at (0.035,
  // 0.005) and 60 at (0.005, 0.065) moved only 0.00355 against each other.
  p.position[60][1] += 0.0006;
  EXPECT_FALSE(nl.update(p));
  p.position[4][0] -= 0.0006;  // 4, next to 3, the other way: 0.0041 against it
  EXPECT_TRUE(nl.update(p));
  EXPECT_EQ(nl.builds(), 2);
  // The whole block moved as one by five skins: nothing moved against anything.
  for (auto& x : p.position) x += Vec<2>(0.02, -0.01);
  EXPECT_FALSE(nl.update(p));
  // Opposite corners, in cells that are not neighbours, 0.0071 towards each other: they are
  // still 0.12 m apart, so no rebuild; the same towards a neighbour of particle 0 would be.
  p.position[0] += Vec<2>(0.0025, 0.0025);
  p.position[99] -= Vec<2>(0.0025, 0.0025);
  EXPECT_FALSE(nl.update(p));
  p.position[11] -= Vec<2>(0.0025, 0.0025);
  EXPECT_TRUE(nl.update(p));
  p.position[3][0] = std::numeric_limits<double>::quiet_NaN();  // a NaN always rebuilds
  EXPECT_TRUE(nl.update(p));
}

// The criterion is exact in the direction that matters: whenever it says "not stale", the
// lists hold every pair within the cut-off (brute force). 120 trials: a random translation
// of everything by up to 0.05 m (five skins) and random moves of up to 0.009 m for a random
// share of the particles, so both answers occur, and "not stale" also where the two largest
// displacements alone would have rebuilt.
TEST(Neighbours, ListsAreCompleteWheneverTheyAreNotStale) {
  std::mt19937 rng(51);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles<2> base;
  for (int k = 0; k < 400; ++k)
    base.add(Vec<2>(0.5 * u(rng), 0.25 * u(rng)), k % 7 == 0 ? Kind::dummy : Kind::fluid, -1);
  int fresh = 0, fresh_by_relative = 0, stale = 0;
  for (int trial = 0; trial < 120; ++trial) {
    Particles<2> p = base;
    NeighborList<2> nl(0.04, 0.01);
    nl.build(p);
    const Vec<2> shift(0.1 * u(rng) - 0.05, 0.1 * u(rng) - 0.05);
    const double share = u(rng), amplitude = 0.009 * u(rng);
    double d1 = 0.0, d2 = 0.0;
    for (auto& x : p.position) {
      Vec<2> d = shift;
      if (u(rng) < share) d += amplitude * Vec<2>(2.0 * u(rng) - 1.0, 2.0 * u(rng) - 1.0);
      x += d;
      const double m = d.norm();
      if (m > d1) {
        d2 = d1;
        d1 = m;
      } else if (m > d2) {
        d2 = m;
      }
    }
    if (nl.stale(p)) {
      ++stale;
      continue;
    }
    ++fresh;
    fresh_by_relative += d1 + d2 >= 0.01;
    std::set<std::pair<int, int>> in_list;
    for (const auto& pair : listPairs(p, nl)) in_list.insert(pair);
    for (const auto& pair : bruteForcePairs(p, 0.04))
      ASSERT_TRUE(in_list.count(pair))
          << "trial " << trial << ": " << pair.first << " " << pair.second;
  }
  EXPECT_GT(stale, 10);
  EXPECT_GT(fresh, 10);
  EXPECT_GT(fresh_by_relative, 10);
}

// The lists stay exact under the relaxed criterion: random displacements that keep the two
// largest below the skin, then the list (not rebuilt) against brute force at the cut-off.
TEST(Neighbours, ListsStayCompleteWithoutRebuild) {
  Particles<2> p = randomPoints(46);
  // A pair just outside the list radius (0.05) at the build, far from the random points.
  p.add(Vec<2>(2.0, 2.0), Kind::fluid, -1);
  p.add(Vec<2>(2.0501, 2.0), Kind::fluid, -1);
  const std::size_t a = p.size() - 2, b = p.size() - 1;
  NeighborList<2> nl(0.04, 0.01);
  nl.build(p);
  const std::vector<Vec<2>> x0 = p.position;
  std::mt19937 rng(47);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t i = 0; i < a; ++i)
    if (p.kind[i] != Kind::dummy) p.position[i] += Vec<2>(0.0012 * u(rng), 0.0012 * u(rng));
  p.position[10] = x0[10] + Vec<2>(0.0079, 0.0);  // a fast one: 0.0079 + <= 0.0017 < 0.01
  ASSERT_FALSE(nl.update(p));
  // The pair closes in by 0.0049 each (0.0098 < skin): 0.0403 apart, still beyond the cut-off.
  p.position[10] = x0[10];
  p.position[a] = x0[a] + Vec<2>(0.0049, 0.0);
  p.position[b] = x0[b] - Vec<2>(0.0049, 0.0);
  ASSERT_FALSE(nl.update(p));
  EXPECT_GT((p.position[b] - p.position[a]).norm(), 0.04);
  std::set<std::pair<int, int>> in_list;
  for (const auto& pair : listPairs(p, nl)) in_list.insert(pair);
  for (const auto& pair : bruteForcePairs(p, 0.04))
    EXPECT_TRUE(in_list.count(pair)) << pair.first << " " << pair.second;
  // By 0.0051 each (0.0102 >= skin) they would be 0.0399 apart, inside the cut-off and
  // missing from the old lists: the update must rebuild, and then lists them.
  p.position[a] = x0[a] + Vec<2>(0.0051, 0.0);
  p.position[b] = x0[b] - Vec<2>(0.0051, 0.0);
  EXPECT_TRUE(nl.update(p));
  EXPECT_TRUE(std::binary_search(nl.begin(a), nl.end(a), static_cast<std::int32_t>(b)));
}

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
