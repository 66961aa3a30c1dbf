// Cell-list neighbour search producing Verlet lists (cut-off r_list = r_e,large + skin),
// rebuilt only when some particle has moved more than skin / 2 since the last build.
#pragma once

#include <cstdint>
#include <vector>

#include "particles.hpp"

namespace greenmps {

template <int Dim>
class NeighborList {
 public:
  /// `cutoff` is the largest operator radius; `skin` the extra margin [m].
  NeighborList(double cutoff, double skin) : cutoff_(cutoff), skin_(skin) {}

  /// Rebuilds if needed for the current positions; returns true when it rebuilt.
  /// Rows are built for fluid and wall particles; dummy particles get empty rows (they
  /// need no operator of their own) but appear as neighbours of the others.
  bool update(const Particles<Dim>& particles);
  /// Unconditional rebuild.
  void build(const Particles<Dim>& particles);

  /// Neighbours j ≠ i with |r_j − r_i| < cutoff + skin at build time, in increasing index
  /// order, so that sums over them depend neither on the thread count nor on the build.
  const std::int32_t* begin(std::size_t i) const { return index_.data() + start_[i]; }
  const std::int32_t* end(std::size_t i) const { return index_.data() + start_[i + 1]; }
  std::size_t rowSize(std::size_t i) const { return start_[i + 1] - start_[i]; }
  std::size_t entries() const { return index_.size(); }
  long builds() const { return builds_; }
  double listRadius() const { return cutoff_ + skin_; }

 private:
  double cutoff_;
  double skin_;
  long builds_ = 0;
  std::vector<std::uint32_t> start_;
  std::vector<std::int32_t> index_;
  std::vector<Vec<Dim>> built_at_;
  // Cell list scratch.
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::int32_t> cell_items_;
  std::vector<std::uint32_t> cell_of_;
};

}  // namespace greenmps
