// The hexagonal rows of particles.packing = "hexagonal", fitted to a fluid box: plain
// arithmetic that the case loader's checks (without the geometry and Eigen) and the particle
// generation share.
#pragma once

#include <cmath>

#include "case/case_config.hpp"

namespace greenmps {

/// The spacing of the hexagonal lattice with the square lattice's number density
/// (a² √3/2 = l0²): a = (2/√3)^½ l0 = 1.0746 l0, its rows √3/2 a = 0.9306 l0 apart.
inline constexpr double kHexagonalSpacing = 1.074569931823542;
/// Its rows' spacing, √3/2 of it [l0].
inline constexpr double kHexagonalRowSpacing = 0.9306048591020996;

/// Hexagonal rows fitted to a width × height box: `columns` = round(width / (1.0746 l0)) and
/// `rows` = round(height / (0.9306 l0)), a = width / columns, h = height / rows. Row k sits at
/// (k + ½) h above the box's floor; even rows (k = 0, 2, …) hold `columns` particles at
/// (m + ½) a from its left side, odd rows `columns` − 1 at (m + 1) a. Every particle is then
/// at least a/2 from the box's sides and h/2 from its floor and top, and each (but at the
/// box's edges) has the neighbours of the RowLattice {a, h, ½}, on which pnd0 and λ0 are
/// summed: no particle starts compressed or stretched against the constants.
struct HexagonalRows {
  long columns = 0;
  long rows = 0;
  double a = 0.0;  // [m]
  double h = 0.0;  // [m]
};
inline HexagonalRows fitHexagonalRows(double width, double height, double l0) {
  HexagonalRows r;
  r.columns = std::lround(width / (kHexagonalSpacing * l0));
  r.rows = std::lround(height / (kHexagonalRowSpacing * l0));
  r.a = r.columns > 0 ? width / static_cast<double>(r.columns) : 0.0;
  r.h = r.rows > 0 ? height / static_cast<double>(r.rows) : 0.0;
  return r;
}

/// The rows fitted to a box shape (min, max).
inline HexagonalRows fitHexagonalRows(const Shape& box, double l0) {
  return fitHexagonalRows(box.max[0] - box.min[0], box.max[1] - box.min[1], l0);
}

}  // namespace greenmps
