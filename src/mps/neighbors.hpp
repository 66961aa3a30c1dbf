// Cell-list neighbour search producing Verlet lists (cut-off r_list = r_e,large + skin),
// rebuilt only when two particles may have moved by the skin against each other since the
// last build, and optionally a second, inner list (r_e,small + skin) for the small-radius
// operators.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "mps/particles.hpp"

namespace greenmps {

/// Compressed rows of neighbour indices: row i is [begin(i), end(i)).
struct NeighborRows {
  const std::uint32_t* start = nullptr;
  const std::int32_t* index = nullptr;
  const std::int32_t* begin(std::size_t i) const { return index + start[i]; }
  const std::int32_t* end(std::size_t i) const { return index + start[i + 1]; }
};

template <int Dim>
class NeighborList {
 public:
  /// `cutoff` is the largest operator radius; `skin` the extra margin [m]. With
  /// 0 < inner_cutoff < cutoff the build also keeps, per row, the neighbours closer than
  /// inner_cutoff + skin (same order), which within() hands to operators of that radius:
  /// r_e,small = 2.1 l0 needs ~18 of the ~58 entries of an r_e,large = 4 l0 row.
  NeighborList(double cutoff, double skin, double inner_cutoff = 0.0)
      : cutoff_(cutoff),
        skin_(skin),
        inner_cutoff_(inner_cutoff > 0.0 && inner_cutoff < cutoff ? inner_cutoff : 0.0) {}

  /// Rebuilds if needed for the current positions (stale()); returns true when it rebuilt.
  /// Rows are built for fluid and wall particles; dummy particles get empty rows (they
  /// need no operator of their own) but appear as neighbours of the others.
  bool update(const Particles<Dim>& particles);
  /// True when the lists may miss a pair within the cutoff: the particle count changed, a
  /// position is not finite, or the two largest displacements since the build sum to the
  /// skin or more and two particles in neighbouring cells (side ≥ cutoff) may have moved by
  /// the skin against each other (relativeDisplacementsBelowSkin()). Not safe to call from
  /// two threads at once on one list: it uses the list's scratch.
  bool stale(const Particles<Dim>& particles) const;
  /// Unconditional rebuild at the current positions.
  void build(const Particles<Dim>& particles) { build(particles, particles.position); }
  /// Unconditional rebuild with the particles at `at`, e.g. the positions of an earlier
  /// build (origin()) kept in a checkpoint: the lists are then exactly that build's.
  void build(const Particles<Dim>& particles, const std::vector<Vec<Dim>>& at);
  /// The order that sorts the particles by the cell of a build at their current positions:
  /// order[k] is the particle that goes to place k (stable: by index within a cell). With
  /// the particles in that order, a row's candidates are one contiguous index range per line of
  /// cells in increasing order, read without the cell list's indirection and without a merge, and
  /// neighbours sit close in memory for every operator and for the matrix. Returns false when
  /// the particles are already in that order (order is then the identity).
  bool cellOrder(const Particles<Dim>& particles, std::vector<std::int32_t>& order);
  /// Unconditional rebuild right after the particles were permuted by the order of the last
  /// cellOrder() and not moved: that call's grid holds them in cell order, so the build uses
  /// it instead of binning them again. Throws std::logic_error without such a call before.
  void buildFromCellOrder(const Particles<Dim>& particles);
  /// Positions of the last build (the reference of the rebuild criterion).
  const std::vector<Vec<Dim>>& origin() const { return built_at_; }

  /// Neighbours j ≠ i with |r_j − r_i| < cutoff + skin at build time, in increasing index
  /// order, so that sums over them depend neither on the thread count nor on the build.
  const std::int32_t* begin(std::size_t i) const { return index_.data() + start_[i]; }
  const std::int32_t* end(std::size_t i) const { return index_.data() + start_[i + 1]; }
  std::size_t rowSize(std::size_t i) const { return start_[i + 1] - start_[i]; }
  std::size_t entries() const { return index_.size(); }
  /// Rows holding every pair closer than `radius` (≤ cutoff) at the current positions, in
  /// increasing index order: the inner list when radius ≤ inner cutoff, else the full one.
  /// Both hold all such pairs for the same reason (no two particles moved a skin against
  /// each other since the build, update()), and an operator whose terms vanish beyond
  /// `radius` gets the same sum, bit for bit, from either.
  NeighborRows within(double radius) const {
    if (inner_cutoff_ > 0.0 && radius <= inner_cutoff_)
      return {inner_start_.data(), inner_index_.data()};
    return {start_.data(), index_.data()};
  }
  std::size_t innerEntries() const { return inner_index_.size(); }
  long builds() const { return builds_; }
  double listRadius() const { return cutoff_ + skin_; }

 private:
  std::array<double, 2> twoLargestDisplacements(const Particles<Dim>& particles) const;
  /// True when no two particles in neighbouring cells (side ≥ cutoff) of the current
  /// positions have moved by the skin or more against each other since the build.
  bool relativeDisplacementsBelowSkin(const Particles<Dim>& particles) const;
  /// Grid of cells of side hc_ >= (cutoff + skin) / 2 over `x`, cell of every particle and
  /// the cell list (counting sort by cell); sets contiguous_ when x is already in cell order.
  void makeGrid(const std::vector<Vec<Dim>>& x);
  /// The rows at the positions built_at_, on the grid of the last makeGrid().
  void fillRows(const Particles<Dim>& particles);
  /// Every candidate j of particle i, in a fixed order: f(j, |r_ij| < cutoff + skin), and
  /// cell_done() after each cell (neighbors.cpp).
  template <class Visit, class CellDone>
  void visitCandidates(std::size_t i, Visit&& f, CellDone&& cell_done) const;
  /// How many of the `size` entries of i's full row lie within the inner cutoff + skin.
  std::uint32_t innerCount(std::size_t i, const std::int32_t* row, std::uint32_t size) const;
  /// The inner rows from the full ones, once inner_start_ holds their lengths.
  void fillInnerRows(std::size_t n);
  /// Whether j was within the inner cutoff + skin of i at the build positions.
  bool isInner(std::size_t i, std::int32_t j) const {
    const double h = inner_cutoff_ + skin_;
    return (built_at_[static_cast<std::size_t>(j)] - built_at_[i]).squaredNorm() < h * h;
  }
  long cellCoord(const Vec<Dim>& x, int d) const {
    const double c = std::isfinite(x[d]) ? std::floor((x[d] - lo_[d]) / hc_) : 0.0;
    return std::clamp(static_cast<long>(c), 0L, dims_[d] - 1);
  }

  double cutoff_;
  double skin_;
  double inner_cutoff_;  // 0: no inner list
  long builds_ = 0;
  std::vector<std::uint32_t> start_;
  std::vector<std::int32_t> index_;
  std::vector<std::uint32_t> inner_start_;
  std::vector<std::int32_t> inner_index_;
  std::vector<Vec<Dim>> built_at_;
  // Grid and cell list of the last makeGrid().
  Vec<Dim> lo_ = Vec<Dim>::Zero();
  double hc_ = 0.0;
  std::array<long, 3> dims_{1, 1, 1};
  bool contiguous_ = false;    // particles in cell order: cell c holds [cell_start_[c], [c+1])
  bool ordered_grid_ = false;  // the grid is cellOrder()'s, which the next build may reuse
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::int32_t> cell_items_;
  std::vector<std::uint32_t> cell_of_;
  // Scratch of relativeDisplacementsBelowSkin(): per cell the box of the displacements.
  mutable std::vector<double> displacement_box_;
};

}  // namespace greenmps
