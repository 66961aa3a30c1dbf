// The two-level preconditioner's kept coarse operator, as plain data: what a later step needs
// to go on with it, and what a checkpoint stores so that a resumed run reuses exactly the
// operator the uninterrupted run would (MpsSolver::coarseState / restore).
#pragma once

#include <cstdint>
#include <vector>

namespace greenmps {

struct CoarseOperatorState {
  int age = 0;  // steps served since its setup; 0: none kept (the next step sets one up)
  // The aggregates' cells: table[cell] is the aggregate of a cell (−1: none) on the grid of
  // cells lo + [0, dims) per dimension (side method.ppe_coarse_size l0).
  std::vector<std::int64_t> lo, dims;
  std::vector<std::int32_t> table;
  // A_c, compressed columns (symmetric, both triangles).
  std::vector<std::int32_t> outer, inner;
  std::vector<double> values;
};

}  // namespace greenmps
