// The MPS weight function and the lattice constants pnd0 and λ0 (paper Eq. 2–3).
#pragma once

#include <cmath>

#include "mps/vec.hpp"

namespace greenmps {

/// w(r) = r_e / r − 1 for 0 < r ≤ r_e, 0 otherwise (paper Eq. 2).
inline double weight(double r, double re) {
  return (r > 0.0 && r < re) ? re / r - 1.0 : 0.0;
}

/// The support test 0 < r² < r_e² of weightFromSquared, for passes that must agree with it
/// on which pairs count (near r_e the weight itself can round to 0 inside the support).
inline bool inSupport(double r2, double re) {
  return r2 > 0.0 && r2 < re * re;
}

/// The weight from r²: the square root is taken only inside the support, which most entries
/// of a Verlet list (cut at the large radius) are not for the small radius.
inline double weightFromSquared(double r2, double re) {
  return inSupport(r2, re) ? re / std::sqrt(r2) - 1.0 : 0.0;
}

/// Constants of a fully filled square (Dim = 2) or cubic (Dim = 3) lattice of spacing l0,
/// computed by direct summation over the lattice (SPEC §2).
struct LatticeConstants {
  double pnd0 = 0.0;              // Σ_j w(|r_j|)
  double lambda0 = 0.0;           // Σ_j w |r_j|² / Σ_j w   [m²]
  int neighbours = 0;             // lattice points with 0 < |r| < r_e
  double inverse_sum = 0.0;       // Σ_j 1/|r_j| [1/m]: the higher-order Laplacian's scale
  double inverse_cube_sum = 0.0;  // Σ_j 1/|r_j|³ [1/m³]: its full-lattice diagonal
};

/// `re` and `l0` in metres; λ0 is returned in m².
template <int Dim>
LatticeConstants latticeConstants(double re, double l0);

/// A 2D lattice of rows `h` apart, points `a` apart along each row, every odd row offset
/// along the row by `shift` a: the square lattice is {l0, l0, 0}; the hexagonal rows of
/// particles.packing = "hexagonal" are {a, h, ½} (packing.hpp, fitHexagonalRows).
struct RowLattice {
  double a = 0.0;      // [m]
  double h = 0.0;      // [m]
  double shift = 0.0;  // in units of a
};

/// The constants of a fully filled RowLattice, by direct summation as latticeConstants:
/// the pnd0 and λ0 of a fluid generated on it (the sums are the same from any of its points).
LatticeConstants rowLatticeConstants(double re, const RowLattice& lattice);

}  // namespace greenmps
