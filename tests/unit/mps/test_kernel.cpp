// The kernel's lattice constants (mps/kernel.hpp): pnd0, λ0 and the inverse-distance sums of
// the square lattice and of hexagonal rows, against SPEC §2 and closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "case/packing.hpp"
#include "mps/kernel.hpp"

using namespace greenmps;

// SPEC §2 check values (4 decimals given there; the sums are exact, so 1e-4 is the
// precision of the quoted numbers, not a loosened tolerance).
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
