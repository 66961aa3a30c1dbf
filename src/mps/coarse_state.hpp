// The two-level preconditioner's kept coarse operator, as plain data: what a later step needs
// to go on with it, and what a checkpoint stores so that a resumed run reuses exactly the
// operator the uninterrupted run would (MpsSolver::coarseState / restore).
#pragma once

#include <cstdint>
#include <string>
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

/// Why `s` cannot be a kept operator of a `dim`-dimensional solver ("" when it can): the grid,
/// the table and A_c must agree, so that a step that reuses it reads nothing out of range.
inline std::string coarseStateProblem(const CoarseOperatorState& s, int dim) {
  if (s.age < 0) return "negative age";
  if (s.age == 0) return "";
  if (s.lo.size() != static_cast<std::size_t>(dim) ||
      s.dims.size() != static_cast<std::size_t>(dim))
    return "a grid of another dimension";
  constexpr std::int64_t kLimit = std::int64_t{1} << 31;  // cells are clamped to ±2^30
  bool empty = false;
  for (int d = 0; d < dim; ++d) {
    if (s.lo[d] < -kLimit || s.lo[d] > kLimit || s.dims[d] < 0 || s.dims[d] > kLimit)
      return "a grid out of range";
    empty = empty || s.dims[d] == 0;
  }
  // The product of the dims, without overflow: it must equal the table's size.
  std::uint64_t cells = empty ? 0 : 1;
  for (int d = 0; d < dim && !empty; ++d) {
    const auto n = static_cast<std::uint64_t>(s.dims[d]);
    if (cells > s.table.size() / n) return "a cell table that does not match its grid";
    cells *= n;
  }
  if (cells != s.table.size()) return "a cell table that does not match its grid";
  if (s.outer.empty() || s.outer.front() != 0 ||
      static_cast<std::uint64_t>(s.outer.back()) != s.inner.size() ||
      s.inner.size() != s.values.size())
    return "a matrix whose sizes do not agree";
  const auto columns = static_cast<std::int64_t>(s.outer.size() - 1);
  for (std::size_t k = 0; k + 1 < s.outer.size(); ++k)
    if (s.outer[k] > s.outer[k + 1]) return "a matrix whose columns do not increase";
  for (const std::int32_t i : s.inner)
    if (i < 0 || i >= columns) return "a matrix entry outside the matrix";
  for (const std::int32_t g : s.table)
    if (g < -1 || g >= columns) return "a cell table naming an aggregate the matrix lacks";
  return "";
}

}  // namespace greenmps
