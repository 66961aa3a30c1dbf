// The two-level PCG preconditioner's aggregation (docs/algorithm.md step 6): the unknowns
// grouped by square (cubic) cells, and the coarse operator kept over several steps.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "mps/coarse_state.hpp"
#include "mps/particles.hpp"
#include "mps/ppe.hpp"

namespace greenmps {

/// Groups the PPE's unknowns into aggregates, the cells of side `cell_size` they lie in
/// (numbered in cell order: x, then y, then z; rows in increasing order inside each), and
/// keeps the CoarseCorrection over them. A_c = R A Rᵀ is formed and factorised every `reuse`
/// steps (every step while the cells span a sparse grid, a few particles far from the rest:
/// no cell table is kept then); in between the aggregates keep their cells (a row goes to the
/// aggregate of the cell it is in now, none if that cell had no unknown at the setup) and A_c
/// its values. The
/// numbering depends only on the particle order, so the preconditioner, like every other
/// part of the step, is independent of the thread count.
template <int Dim>
class TwoLevelPreconditioner {
 public:
  TwoLevelPreconditioner(double cell_size, int reuse) : h_(cell_size), reuse_(reuse) {}

  /// Aggregates the rows (row k is the unknown of particle particle_of[k]) and either sets up
  /// a new coarse operator from `a` or reassigns the kept one (which does not read `a`).
  void update(const Particles<Dim>& p, const std::vector<std::int32_t>& particle_of,
              const CsrMatrix& a);
  const CoarseCorrection& coarse() const { return coarse_; }

  /// The kept coarse operator (age 0 when none), for a checkpoint.
  CoarseOperatorState state() const;
  /// Goes on with a kept operator (state() of an earlier preconditioner); age 0 sets up
  /// afresh at the next update(). Throws std::invalid_argument when the state is
  /// inconsistent (coarseStateProblem).
  void restore(const CoarseOperatorState& s);

 private:
  /// Cell coordinates of every row (cells_), clamped to ±2^30, and their bounds.
  void cellsOf(const Particles<Dim>& p, const std::vector<std::int32_t>& particle_of,
               std::array<std::int64_t, Dim>& lo, std::array<std::int64_t, Dim>& hi);
  /// The rows into the aggregates of the kept operator, by the cell table kept from it.
  void reassignToKeptCells(std::size_t n);
  /// New aggregates over the cells [lo, hi], a new A_c and its factor.
  void setUp(std::size_t n, const std::array<std::int64_t, Dim>& lo,
             const std::array<std::int64_t, Dim>& hi, const CsrMatrix& a);

  double h_;
  int reuse_;
  CoarseCorrection coarse_;
  std::vector<std::int32_t> aggregate_of_, members_;
  std::vector<std::uint32_t> member_start_;
  std::vector<std::int32_t> cells_;         // cell coordinates per unknown
  std::vector<std::uint32_t> key_, count_;  // counting sort of the aggregates
  // The aggregates' cells at the last setup, for the steps that reuse it: table_[cell] is the
  // aggregate of a cell (−1: none), on the grid of cells lo_ + [0, dims_); age_ steps since.
  std::array<std::int64_t, Dim> lo_{};
  std::array<std::int64_t, Dim> dims_{};
  std::vector<std::int32_t> table_;
  int age_ = 0;
};

}  // namespace greenmps
