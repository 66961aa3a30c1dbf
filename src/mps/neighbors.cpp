// Cell list (counting sort by cell) and two-pass CSR Verlet lists.
#include "mps/neighbors.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "mps/buffers.hpp"
#include "mps/parallel.hpp"

namespace greenmps {

template <int Dim>
bool NeighborList<Dim>::stale(const Particles<Dim>& particles) const {
  if (built_at_.size() != particles.size()) return true;
  const auto [d1, d2] = twoLargestDisplacements(particles);
  if (d1 + d2 < skin_) return false;  // no two particles can have closed in by the skin
  if (!std::isfinite(d1)) return true;
  return !relativeDisplacementsBelowSkin(particles);
}

template <int Dim>
bool NeighborList<Dim>::relativeDisplacementsBelowSkin(const Particles<Dim>& particles) const {
  // A pair missing from the lists was at least cutoff + skin apart at the build; it is now
  // within the cut-off only if |Δr_j − Δr_i| ≥ skin. Such a pair is now in one cell or two
  // neighbouring ones of a grid of side ≥ cutoff over the current positions, so it suffices
  // that for every such pair of cells (A, B) the box bounding the displacements Δr of both
  // has a diagonal below the skin: it bounds |Δr_j − Δr_i| of every pair in A ∪ B. Unlike
  // the two largest displacements this does not see a translation (a jet moving as one
  // piece, a particle thrown far from the rest), only how far particles moved against
  // their surroundings. False (rebuild) when the grid would have more cells than n / 2.
  const std::size_t n = particles.size();
  if (n == 0) return true;
  Vec<Dim> lo = particles.position[0], hi = lo;
  for (const auto& x : particles.position) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  // Cells a little wider than the cut-off, so that rounding in (x − lo) / side cannot put a
  // pair closer than the cut-off two cells apart.
  const double side = cutoff_ * (1.0 + 1e-9);
  std::array<long, 3> dims{1, 1, 1};
  double cells = 1.0;
  for (int d = 0; d < Dim; ++d) {
    const double span = std::floor((hi[d] - lo[d]) / side) + 1.0;
    cells *= span;
    if (!(cells <= 0.5 * static_cast<double>(n) + 64.0)) return false;
    dims[d] = static_cast<long>(span);
  }
  // Per cell, the box of its displacements: lower corner then upper, Dim values each.
  auto& box = displacement_box_;
  box.assign(static_cast<std::size_t>(cells) * 2 * Dim, std::numeric_limits<double>::infinity());
  for (std::size_t c = 0; c < static_cast<std::size_t>(cells); ++c)
    for (int d = 0; d < Dim; ++d)
      box[(c * 2 + 1) * Dim + d] = -std::numeric_limits<double>::infinity();
  auto cellOf = [&](const Vec<Dim>& x) {
    std::size_t c = 0;
    for (int d = Dim - 1; d >= 0; --d) {
      const double f = std::floor((x[d] - lo[d]) / side);
      const long k = std::isfinite(f) ? std::clamp(static_cast<long>(f), 0L, dims[d] - 1) : 0L;
      c = c * static_cast<std::size_t>(dims[d]) + static_cast<std::size_t>(k);
    }
    return c;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t c = cellOf(particles.position[i]);
    const Vec<Dim> dr = particles.position[i] - built_at_[i];
    for (int d = 0; d < Dim; ++d) {
      box[c * 2 * Dim + d] = std::min(box[c * 2 * Dim + d], dr[d]);
      box[(c * 2 + 1) * Dim + d] = std::max(box[(c * 2 + 1) * Dim + d], dr[d]);
    }
  }
  const double skin2 = skin_ * skin_;
  auto empty = [&](std::size_t c) { return !(box[c * 2 * Dim] <= box[(c * 2 + 1) * Dim]); };
  // Each pair of neighbouring cells once: B at an offset in {−1, 0, 1}^Dim, B ≥ A.
  constexpr int kOffsets = Dim == 2 ? 9 : 27;
  for (std::size_t ca = 0; ca < static_cast<std::size_t>(cells); ++ca) {
    if (empty(ca)) continue;
    std::array<long, 3> a{0, 0, 0};
    for (std::size_t d = 0, r = ca; d < static_cast<std::size_t>(Dim); ++d) {
      a[d] = static_cast<long>(r % static_cast<std::size_t>(dims[d]));
      r /= static_cast<std::size_t>(dims[d]);
    }
    for (int o = 0; o < kOffsets; ++o) {
      std::size_t cb = 0;
      bool inside = true;
      for (int d = Dim - 1; d >= 0; --d) {
        const int step = d == 0 ? 1 : d == 1 ? 3 : 9;
        const long b = a[d] + (o / step) % 3 - 1;
        inside = inside && b >= 0 && b < dims[d];
        cb = cb * static_cast<std::size_t>(dims[d]) + static_cast<std::size_t>(std::max(b, 0L));
      }
      if (!inside || cb < ca || empty(cb)) continue;
      double diag2 = 0.0;
      for (int d = 0; d < Dim; ++d) {
        const double low = std::min(box[ca * 2 * Dim + d], box[cb * 2 * Dim + d]);
        const double high = std::max(box[(ca * 2 + 1) * Dim + d], box[(cb * 2 + 1) * Dim + d]);
        diag2 += (high - low) * (high - low);
      }
      if (!(diag2 < skin2)) return false;
    }
  }
  return true;
}

template <int Dim>
bool NeighborList<Dim>::update(const Particles<Dim>& particles) {
  const bool rebuild = stale(particles);
  if (rebuild) build(particles);
  return rebuild;
}

template <int Dim>
std::array<double, 2> NeighborList<Dim>::twoLargestDisplacements(
    const Particles<Dim>& particles) const {
  // A pair missing from the lists was at least h = cutoff + skin apart at the build; after
  // displacements d_i and d_j it is at least h − d_i − d_j apart, so the lists stay complete
  // while the two largest displacements (of distinct particles) sum to less than the skin.
  // This is the textbook "max displacement < skin/2" made exact for the pair: one fast
  // spray particle alone no longer forces a rebuild at half the skin.
  constexpr std::size_t kBlock = 4096;
  const std::size_t n = particles.size();
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  thread_local std::vector<std::array<double, 2>> part;
  part.assign(blocks, {0.0, 0.0});
  auto top2 = [](std::array<double, 2>& t, double d) {
    if (d > t[0] || std::isnan(d)) {
      t[1] = t[0];
      t[0] = std::isnan(d) ? std::numeric_limits<double>::infinity() : d;
    } else if (d > t[1]) {
      t[1] = d;
    }
  };
  auto* out = part.data();
  parallelFor(blocks, [&](std::size_t b) {
    std::array<double, 2> t{0.0, 0.0};
    const std::size_t end = std::min(n, (b + 1) * kBlock);
    for (std::size_t i = b * kBlock; i < end; ++i)
      top2(t, (particles.position[i] - built_at_[i]).squaredNorm());
    out[b] = t;
  });
  std::array<double, 2> t{0.0, 0.0};
  for (const auto& q : part) {
    top2(t, q[0]);
    top2(t, q[1]);
  }
  return {std::sqrt(t[0]), std::sqrt(t[1])};
}

namespace {

// Cells per cut-off: the grid's cells have side h / kCellsPerCutoff (h = cutoff + skin).
constexpr long kCellsPerCutoff = 2;
// Cells a row's candidates can come from, one increasing run each (2D: 25, 3D: 125).
constexpr std::size_t kMaxRuns = 125;

/// Sorts row[0, ends[runs-1]), made of `runs` increasing runs ending at ends[k], by merging
/// neighbouring runs pass after pass through a per-thread buffer: about log2(runs) linear
/// passes instead of a comparison sort (which took 20 % of the Koshizuka & Oka dam break).
void mergeRuns(std::int32_t* row, std::uint32_t* ends, int runs) {
  if (runs <= 1) return;
  thread_local std::vector<std::int32_t> buffer;
  const std::uint32_t n = ends[runs - 1];
  if (buffer.size() < n) buffer.resize(n);
  std::int32_t* src = row;
  std::int32_t* dst = buffer.data();
  while (runs > 1) {
    int merged = 0;
    std::uint32_t begin = 0;
    for (int k = 0; k < runs; k += 2) {
      const std::uint32_t mid = ends[k];
      const std::uint32_t end = k + 1 < runs ? ends[k + 1] : mid;
      std::merge(src + begin, src + mid, src + mid, src + end, dst + begin);
      ends[merged++] = end;
      begin = end;
    }
    runs = merged;
    std::swap(src, dst);
  }
  if (src != row) std::copy(src, src + n, row);
}

}  // namespace

template <int Dim>
void NeighborList<Dim>::makeGrid(const std::vector<Vec<Dim>>& x) {
  const std::size_t n = x.size();
  const double h = cutoff_ + skin_;
  // Bounding box of the particles and a grid of cells (side below). Coordinates are clamped
  // to the grid, which keeps the search exact: clamping never separates close particles.
  Vec<Dim> lo = Vec<Dim>::Constant(std::numeric_limits<double>::max());
  Vec<Dim> hi = Vec<Dim>::Constant(std::numeric_limits<double>::lowest());
  for (std::size_t i = 0; i < n; ++i) {
    if (!x[i].allFinite()) continue;
    lo = lo.cwiseMin(x[i]);
    hi = hi.cwiseMax(x[i]);
  }
  // Cells of side hc >= h / kCellsPerCutoff: the kCellsPerCutoff cells on each side of a
  // particle's cell hold every pair closer than h. hc = h / kCellsPerCutoff unless a few
  // far-flung particles would make the grid much larger than the particle count (memory and
  // time for empty cells): then the cells grow until the grid has at most max(8 n, 4096)
  // cells. Larger cells cost more distance checks, never a missed pair.
  std::array<long, 3> dims{1, 1, 1};
  for (int d = 0; d < Dim; ++d) {
    if (n == 0 || hi[d] < lo[d]) {
      lo[d] = 0.0;
      hi[d] = 0.0;
    }
    lo[d] = std::max(lo[d], -1e150);  // keeps hi - lo finite; clamping is exact (monotone)
    hi[d] = std::min(hi[d], 1e150);
  }
  const double max_cells = std::max(8.0 * static_cast<double>(n), 4096.0);
  double hc = h / kCellsPerCutoff;
  for (int attempt = 0; attempt < 64; ++attempt) {
    double total = 1.0;
    for (int d = 0; d < Dim; ++d) total *= std::floor((hi[d] - lo[d]) / hc) + 1.0;
    if (total <= max_cells) break;
    hc *= std::max(1.01, std::pow(total / max_cells, 1.0 / Dim));
  }
  for (int d = 0; d < Dim; ++d) dims[d] = static_cast<long>((hi[d] - lo[d]) / hc) + 1;
  lo_ = lo;
  hc_ = hc;
  dims_ = dims;
  const std::size_t cells = static_cast<std::size_t>(dims[0] * dims[1] * dims[2]);
  cell_of_.resize(n);
  parallelFor(n, [&](std::size_t i) {
    long c = 0;
    for (int d = Dim - 1; d >= 0; --d) c = c * dims[d] + cellCoord(x[i], d);
    cell_of_[i] = static_cast<std::uint32_t>(c);
  });
  cell_start_.assign(cells + 1, 0);
  contiguous_ = true;
  for (std::size_t i = 0; i < n; ++i) {
    ++cell_start_[cell_of_[i] + 1];
    if (i > 0 && cell_of_[i] < cell_of_[i - 1]) contiguous_ = false;
  }
  for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.resize(n);
  if (contiguous_) return;  // cell c holds the particles [cell_start_[c], cell_start_[c + 1])
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    cell_items_[fill[cell_of_[i]]++] = static_cast<std::int32_t>(i);
}

template <int Dim>
bool NeighborList<Dim>::cellOrder(const Particles<Dim>& particles,
                                  std::vector<std::int32_t>& order) {
  makeGrid(particles.position);
  ordered_grid_ = true;
  order.resize(particles.size());
  if (contiguous_) {
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<std::int32_t>(k);
    return false;
  }
  std::copy(cell_items_.begin(), cell_items_.end(), order.begin());
  return true;
}

template <int Dim>
void NeighborList<Dim>::build(const Particles<Dim>& particles, const std::vector<Vec<Dim>>& at) {
  built_at_ = at;
  makeGrid(built_at_);
  fillRows(particles);
}

template <int Dim>
void NeighborList<Dim>::buildFromCellOrder(const Particles<Dim>& particles) {
  if (!ordered_grid_ || cell_of_.size() != particles.size())
    throw std::logic_error(
        "NeighborList::buildFromCellOrder without a cellOrder() of these "
        "particles before it");
  // The permuted particles fill the same cells in cell order: the cell ranges (cell_start_)
  // are unchanged and each cell's particles are now contiguous.
  built_at_ = particles.position;
  contiguous_ = true;
  fillRows(particles);
}

namespace {

/// A per-thread buffer of at least `size` + 1 entries, for the branch-free fills: every
/// candidate is written and the position advances only for those kept, so one slot past
/// the row may be written.
std::int32_t* rowBuffer(std::size_t size) {
  thread_local std::vector<std::int32_t> buffer;
  if (buffer.size() < size + 1) resizeForOverwrite(buffer, size + 1);
  return buffer.data();
}

}  // namespace

// Visits every candidate j of particle i in a fixed order and calls f(j, |r_ij| < h) for each
// (the callers add the flag instead of branching on it: about half the candidates are in, a
// branch the processor cannot predict), and cell_done() after each cell. The candidates are
// the cells, within kCellsPerCutoff lines of i's, that the disc of radius h around i reaches:
// a line of cells (fixed y, z) whose nearest edge is g away from x_i needs only the x-extent
// ±sqrt(h² − g²). With cells of h/2 that is ~45 % fewer distance checks than the 3^Dim cells of
// side h. The bounds are widened by a margin far above rounding, so no pair closer than h is
// ever left out.
template <int Dim>
template <class Visit, class CellDone>
void NeighborList<Dim>::visitCandidates(std::size_t i, Visit&& f, CellDone&& cell_done) const {
  const auto& x = built_at_;
  const auto& dims = dims_;
  const double h = cutoff_ + skin_;
  const double h2 = h * h;
  const double margin = 1e-7 * h;
  const Vec<Dim>& xi = x[i];
  if (!xi.allFinite()) return;  // no distance to it is < h
  std::array<long, 3> ci{0, 0, 0};
  for (int d = 0; d < Dim; ++d) ci[d] = cellCoord(xi, d);
  std::array<long, 3> lo_c{0, 0, 0};
  std::array<long, 3> hi_c{0, 0, 0};
  for (int d = 1; d < Dim; ++d) {
    lo_c[d] = std::max(ci[d] - kCellsPerCutoff, 0L);
    hi_c[d] = std::min(ci[d] + kCellsPerCutoff, dims[d] - 1);
  }
  // Distance from x_i to the nearest face of the cells of coordinate c along d (0 in i's own
  // line), less the margin.
  auto gap = [&](int d, long c) {
    double g = 0.0;
    if (c > ci[d]) g = lo_[d] + static_cast<double>(c) * hc_ - xi[d];
    if (c < ci[d]) g = xi[d] - (lo_[d] + static_cast<double>(c + 1) * hc_);
    return std::max(g - margin, 0.0);
  };
  for (long cz = lo_c[2]; cz <= hi_c[2]; ++cz) {
    const double gz = Dim == 3 ? gap(2, cz) : 0.0;
    for (long cy = lo_c[1]; cy <= hi_c[1]; ++cy) {
      const double gy = gap(1, cy);
      const double g2 = gy * gy + gz * gz;
      if (g2 >= h2) continue;
      const double w = std::sqrt(h2 - g2) + margin;
      Vec<Dim> edge = xi;
      edge[0] = xi[0] - w;
      const long cx_lo = cellCoord(edge, 0);
      edge[0] = xi[0] + w;
      const long cx_hi = cellCoord(edge, 0);
      const std::size_t line = static_cast<std::size_t>((cz * dims[1] + cy) * dims[0]);
      if (contiguous_) {
        // The cells cx_lo..cx_hi of this line hold one contiguous index range, and the
        // ranges of successive lines increase: the row comes out sorted.
        const std::uint32_t k_end = cell_start_[line + static_cast<std::size_t>(cx_hi) + 1];
        for (std::uint32_t k = cell_start_[line + static_cast<std::size_t>(cx_lo)]; k < k_end;
             ++k) {
          f(static_cast<std::int32_t>(k), k != i && (x[k] - xi).squaredNorm() < h2);
        }
        continue;
      }
      for (long cx = cx_lo; cx <= cx_hi; ++cx) {
        const std::size_t c = line + static_cast<std::size_t>(cx);
        for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
          const std::int32_t j = cell_items_[k];
          f(j, static_cast<std::size_t>(j) != i && (x[j] - xi).squaredNorm() < h2);
        }
        cell_done();
      }
    }
  }
}

template <int Dim>
void NeighborList<Dim>::fillRows(const Particles<Dim>& particles) {
  const std::size_t n = particles.size();
  ++builds_;
  ordered_grid_ = false;
  auto nothing = [] {};
  const bool has_inner = inner_cutoff_ > 0.0;
  if (has_inner) inner_start_.assign(n + 1, 0);

  // Two passes (count, fill) keep the lists compact and the order deterministic.
  start_.assign(n + 1, 0);
  parallelFor(n, [&](std::size_t i) {
    if (particles.kind[i] == Kind::dummy) return;
    std::uint32_t count = 0;
    visitCandidates(
        i, [&](std::int32_t, bool in) { count += in ? 1u : 0u; }, nothing);
    start_[i + 1] = count;
  });
  for (std::size_t i = 0; i < n; ++i) start_[i + 1] += start_[i];
  resizeForOverwrite(index_, start_[n]);
  // Rows in index order: sums over a row then do not depend on the grid the list was built
  // on (a resumed run builds at the restored origin on a grid of its own), and the passes
  // over a row read memory in increasing order. Each cell gives an increasing run (the cell
  // list is filled in index order), so a row is sorted by merging its ≤ 5^Dim runs pairwise.
  // Every candidate is written to a per-thread buffer (rowBuffer) and the position advances
  // only for those within h: then the row is copied out.
  parallelFor(n, [&](std::size_t i) {
    if (particles.kind[i] == Kind::dummy) return;
    const std::uint32_t size = start_[i + 1] - start_[i];
    std::int32_t* const row = rowBuffer(size);
    std::uint32_t m = 0;
    std::array<std::uint32_t, kMaxRuns> ends{};  // ends of the runs, relative to row
    int runs = 0;
    visitCandidates(
        i,
        [&](std::int32_t j, bool in) {
          row[m] = j;
          m += in ? 1u : 0u;
        },
        [&] {
          if (m > (runs ? ends[runs - 1] : 0u)) ends[runs++] = m;
        });
    mergeRuns(row, ends.data(), runs);
    std::copy(row, row + size, index_.data() + start_[i]);
    if (has_inner) inner_start_[i + 1] = innerCount(i, row, size);  // while the row is in cache
  });
  if (has_inner) fillInnerRows(n);
}

template <int Dim>
std::uint32_t NeighborList<Dim>::innerCount(std::size_t i, const std::int32_t* row,
                                            std::uint32_t size) const {
  std::uint32_t count = 0;
  for (std::uint32_t k = 0; k < size; ++k) count += isInner(i, row[k]) ? 1u : 0u;
  return count;
}

// The inner rows: the full rows filtered by |r| < inner cutoff + skin (build positions), so in
// the same increasing order; written without a branch, as the full rows are. inner_start_
// holds each row's length.
template <int Dim>
void NeighborList<Dim>::fillInnerRows(std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) inner_start_[i + 1] += inner_start_[i];
  resizeForOverwrite(inner_index_, inner_start_[n]);
  parallelFor(n, [&](std::size_t i) {
    const std::uint32_t size = inner_start_[i + 1] - inner_start_[i];
    if (size == 0) return;
    std::int32_t* const row = rowBuffer(size);
    std::uint32_t m = 0;
    for (const auto* j = begin(i); j != end(i); ++j) {
      row[m] = *j;
      m += isInner(i, *j) ? 1u : 0u;
    }
    std::copy(row, row + size, inner_index_.data() + inner_start_[i]);
  });
}

template class NeighborList<2>;
template class NeighborList<3>;

}  // namespace greenmps
