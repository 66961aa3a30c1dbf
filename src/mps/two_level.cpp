// The two-level preconditioner's aggregates by cell, set up every ppe_coarse_reuse steps and
// reassigned by the kept cell table in between.
#include "mps/two_level.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace greenmps {

template <int Dim>
void TwoLevelPreconditioner<Dim>::update(const Particles<Dim>& p,
                                         const std::vector<std::int32_t>& particle_of,
                                         const CsrMatrix& a) {
  std::array<std::int64_t, Dim> lo, hi;
  cellsOf(p, particle_of, lo, hi);
  const std::size_t n = particle_of.size();
  if (coarse_.ready() && age_ > 0 && age_ < reuse_) {
    reassignToKeptCells(n);
    ++age_;
  } else {
    setUp(n, lo, hi, a);
  }
}

template <int Dim>
void TwoLevelPreconditioner<Dim>::cellsOf(const Particles<Dim>& p,
                                          const std::vector<std::int32_t>& particle_of,
                                          std::array<std::int64_t, Dim>& lo,
                                          std::array<std::int64_t, Dim>& hi) {
  // Clamped to ±2^30 cells (32-bit, 8 bytes a row in 2D) so that a particle thrown far away
  // (or a NaN, which stops the run at the end of this step) cannot overflow the integer
  // arithmetic, which is done in 64 bits.
  constexpr double kFar = 1073741824.0;  // 2^30
  lo.fill(std::numeric_limits<std::int64_t>::max());
  hi.fill(std::numeric_limits<std::int64_t>::min());
  const std::size_t n = particle_of.size();
  cells_.resize(n * Dim);  // reused: no allocation inside the step once sized
  for (std::size_t k = 0; k < n; ++k) {
    const Vec<Dim>& x = p.position[particle_of[k]];
    for (int d = 0; d < Dim; ++d) {
      const double f = std::floor(x[d] / h_);
      const auto c = static_cast<std::int32_t>(std::isnan(f) ? 0.0 : std::clamp(f, -kFar, kFar));
      cells_[k * Dim + d] = c;
      lo[d] = std::min<std::int64_t>(lo[d], c);
      hi[d] = std::max<std::int64_t>(hi[d], c);
    }
  }
}

template <int Dim>
void TwoLevelPreconditioner<Dim>::reassignToKeptCells(std::size_t n) {
  const std::size_t aggregates = coarse_.aggregates();
  const auto none = static_cast<std::int32_t>(aggregates);
  aggregate_of_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    std::uint64_t c = 0;
    bool inside = true;
    for (int d = 0; d < Dim; ++d) {
      const std::int64_t offset = cells_[k * Dim + d] - lo_[d];
      inside = inside && offset >= 0 && offset < dims_[d];
      c = c * static_cast<std::uint64_t>(dims_[d]) + static_cast<std::uint64_t>(offset);
    }
    const std::int32_t g = inside ? table_[c] : -1;
    aggregate_of_[k] = g >= 0 ? g : none;
  }
  count_.assign(aggregates + 2, 0);
  for (std::size_t k = 0; k < n; ++k) ++count_[static_cast<std::size_t>(aggregate_of_[k]) + 1];
  for (std::size_t g = 0; g + 1 < count_.size(); ++g) count_[g + 1] += count_[g];
  member_start_.assign(count_.begin(), count_.begin() + static_cast<long>(aggregates) + 1);
  members_.resize(count_[aggregates]);  // the rows in no aggregate are left out
  for (std::size_t k = 0; k < n; ++k) {
    const auto g = static_cast<std::size_t>(aggregate_of_[k]);
    if (g < aggregates) members_[count_[g]++] = static_cast<std::int32_t>(k);
  }
  coarse_.reassignSwapping(aggregate_of_, members_, member_start_);
}

template <int Dim>
void TwoLevelPreconditioner<Dim>::setUp(std::size_t n, const std::array<std::int64_t, Dim>& lo,
                                        const std::array<std::int64_t, Dim>& hi,
                                        const CsrMatrix& a) {
  double span = n > 0 ? 1.0 : 0.0;
  for (int d = 0; d < Dim && n > 0; ++d) span *= static_cast<double>(hi[d] - lo[d] + 1);
  auto& order = members_;
  order.resize(n);
  key_.resize(n);
  const bool dense = n > 0 && span <= 4.0 * static_cast<double>(n);
  if (dense) {
    // Counting sort over the grid of cells (stable: rows stay increasing within a cell).
    for (std::size_t k = 0; k < n; ++k) {
      std::uint64_t c = 0;
      for (int d = 0; d < Dim; ++d)
        c = c * static_cast<std::uint64_t>(hi[d] - lo[d] + 1) +
            static_cast<std::uint64_t>(cells_[k * Dim + d] - lo[d]);
      key_[k] = static_cast<std::uint32_t>(c);
    }
    count_.assign(static_cast<std::size_t>(span) + 1, 0);
    for (std::size_t k = 0; k < n; ++k) ++count_[key_[k] + 1];
    for (std::size_t c = 0; c + 1 < count_.size(); ++c) count_[c + 1] += count_[c];
    for (std::size_t k = 0; k < n; ++k) order[count_[key_[k]]++] = static_cast<std::int32_t>(k);
  } else {
    // A sparse grid (a few particles far from the rest): sort by (cell, row).
    for (std::size_t k = 0; k < n; ++k) order[k] = static_cast<std::int32_t>(k);
    std::sort(order.begin(), order.end(), [&](std::int32_t u, std::int32_t v) {
      const auto* cu = &cells_[static_cast<std::size_t>(u) * Dim];
      const auto* cv = &cells_[static_cast<std::size_t>(v) * Dim];
      for (int d = 0; d < Dim; ++d)
        if (cu[d] != cv[d]) return cu[d] < cv[d];
      return u < v;
    });
  }
  auto sameCell = [&](std::int32_t u, std::int32_t v) {
    return std::equal(&cells_[static_cast<std::size_t>(u) * Dim],
                      &cells_[static_cast<std::size_t>(u) * Dim] + Dim,
                      &cells_[static_cast<std::size_t>(v) * Dim]);
  };
  // The rows of an aggregate are consecutive in `order`: each new cell starts one.
  aggregate_of_.assign(n, -1);
  member_start_.clear();
  for (std::size_t m = 0; m < n; ++m) {
    if (m == 0 || !sameCell(order[m], order[m - 1]))
      member_start_.push_back(static_cast<std::uint32_t>(m));
    aggregate_of_[static_cast<std::size_t>(order[m])] =
        static_cast<std::int32_t>(member_start_.size() - 1);
  }
  member_start_.push_back(static_cast<std::uint32_t>(n));
  // The cell table for the steps that reuse this operator (dense grids only: a sparse one,
  // with a particle far from the rest, sets up again next step).
  age_ = dense ? 1 : reuse_;
  if (dense) {
    for (int d = 0; d < Dim; ++d) {
      lo_[d] = lo[d];
      dims_[d] = hi[d] - lo[d] + 1;
    }
    table_.assign(static_cast<std::size_t>(span), -1);
    for (std::size_t k = 0; k < n; ++k) table_[key_[k]] = aggregate_of_[k];
  } else {
    // No table: one left from an earlier, dense setup would name aggregates this operator
    // lacks (state() saves it, and a checkpoint holding it would be refused).
    lo_.fill(0);
    dims_.fill(0);
    table_.clear();
  }
  coarse_.setupSwapping(a, aggregate_of_, members_, member_start_);
}

template <int Dim>
CoarseOperatorState TwoLevelPreconditioner<Dim>::state() const {
  CoarseOperatorState s;
  if (!coarse_.ready() || age_ <= 0) return s;
  s.age = age_;
  s.lo.assign(lo_.begin(), lo_.end());
  s.dims.assign(dims_.begin(), dims_.end());
  s.table = table_;
  coarse_.saveOperator(s.outer, s.inner, s.values);
  return s;
}

template <int Dim>
void TwoLevelPreconditioner<Dim>::restore(const CoarseOperatorState& s) {
  const std::string problem = coarseStateProblem(s, Dim);
  // Named after the caller users meet (MpsSolver::restore, from a checkpoint), as before.
  if (!problem.empty())
    throw std::invalid_argument("MpsSolver::restore: a coarse operator with " + problem);
  age_ = s.age;
  if (s.age > 0) {
    std::copy(s.lo.begin(), s.lo.end(), lo_.begin());
    std::copy(s.dims.begin(), s.dims.end(), dims_.begin());
    table_ = s.table;
    coarse_.restoreOperator(s.outer, s.inner, s.values);
  }
}

template class TwoLevelPreconditioner<2>;
template class TwoLevelPreconditioner<3>;

}  // namespace greenmps
