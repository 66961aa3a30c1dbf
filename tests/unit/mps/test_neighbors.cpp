// The neighbour lists (mps/neighbors.hpp) against brute force: random points in 2D and 3D, cell
// order, inner rows, cell edges and cut-off, far particles, and the skin's rebuild criterion.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include "../test_helpers.hpp"
#include "mps/neighbors.hpp"
#include "mps/operators.hpp"
#include "mps/particles.hpp"

using namespace greenmps;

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
