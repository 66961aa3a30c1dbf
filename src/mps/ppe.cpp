// PPE assembly (paper Eq. 6) and a deterministic Jacobi-PCG. Written by hand rather than
// with Eigen's ConjugateGradient: Eigen's sparse CG reductions are serial, while here every
// kernel (SpMV, dot products, vector updates) runs on all threads with block-ordered sums,
// so the solve is both parallel and bit-identical for any thread count.
#include "mps/ppe.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "mps/buffers.hpp"
#include "mps/kernel.hpp"
#include "mps/parallel.hpp"

namespace greenmps {

void CsrMatrix::multiply(const std::vector<double>& x, std::vector<double>& y) const {
  y.resize(rows);
  parallelFor(rows, [&](std::size_t i) { y[i] = rowTimes(i, x); });
}

template <int Dim>
std::size_t numberUnknowns(const Particles<Dim>& p, std::vector<std::int32_t>& unknown_of,
                           std::vector<std::int32_t>& particle_of) {
  unknown_of.assign(p.size(), -1);
  particle_of.clear();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind[i] != Kind::dummy && !p.surface[i]) {
      unknown_of[i] = static_cast<std::int32_t>(particle_of.size());
      particle_of.push_back(static_cast<std::int32_t>(i));
    }
  }
  return particle_of.size();
}

template <int Dim>
void assemblePpeMatrix(const Particles<Dim>& p, const NeighborList<Dim>& nl,
                       const std::vector<std::int32_t>& unknown_of,
                       const std::vector<std::int32_t>& particle_of, const PpeCoefficients& coef,
                       CsrMatrix& a, std::int64_t max_offset) {
  const std::size_t n = particle_of.size();
  const double c = 2.0 * Dim / (coef.lambda0 * coef.pnd0_large);
  const double re = coef.re_large;
  a.rows = n;
  a.start.assign(n + 1, 0);
  a.diag.resize(n);
  // A pair is in the operator when 0 < r² < r_e²; both passes use exactly this test
  // (inSupport, the one weightFromSquared applies, src/mps/kernel.hpp), so that
  // pass 2 fills every slot pass 1 counted (w itself may round to 0 when r² is within an ulp
  // of r_e²: the entry is then a harmless 0, not a slot left with the previous step's value).
  // Pass 1: row lengths (unknown neighbours within r_e), and the largest |column − row|,
  // which decides whether 16-bit offsets can hold the columns.
  const double span = parallelMax(n, 0.0, [&](std::size_t row) {
    const std::size_t i = static_cast<std::size_t>(particle_of[row]);
    std::uint32_t count = 0;
    std::int64_t far = 0;
    for (const auto* j = nl.begin(i); j != nl.end(i); ++j) {
      const std::int32_t u = unknown_of[*j];
      if (u < 0) continue;
      if (inSupport((p.position[*j] - p.position[i]).squaredNorm(), re)) {
        ++count;
        far =
            std::max(far, std::abs(static_cast<std::int64_t>(u) - static_cast<std::int64_t>(row)));
      }
    }
    a.start[row + 1] = count;
    return static_cast<double>(far);
  });
  for (std::size_t row = 0; row < n; ++row) a.start[row + 1] += a.start[row];
  a.wide = span > static_cast<double>(std::min(max_offset, CsrMatrix::kMaxOffset));
  if (a.wide) {
    resizeForOverwrite(a.col_wide, a.start[n]);
    std::vector<std::int16_t>().swap(a.offset);
  } else {
    resizeForOverwrite(a.offset, a.start[n]);
    std::vector<std::int32_t>().swap(a.col_wide);
  }
  resizeForOverwrite(a.val, a.start[n]);
  // Pass 2: values. The entry (c w_ij, or K / r³) is rounded to float once, and the diagonal sums
  // the rounded value, so that the row sum stays exactly the shift (for a Dirichlet neighbour,
  // whose entry is not stored, the double value). The arrays are read through local
  // pointers (the stores into the matrix would otherwise make the compiler reload every
  // vector's data pointer per entry), and the column storage is chosen outside the loop.
  const Vec<Dim>* const x = p.position.data();
  const Kind* const kind = p.kind.data();
  const std::int32_t* const unknown = unknown_of.data();
  float* const val = a.val.data();
  const double shift = coef.compressibility;
  const std::vector<double>* const penalty = coef.penalty;
  // The pair's entry, chosen outside the loop (a branch per entry costs the standard
  // Laplacian's assembly a few per cent): c w, or the higher-order K / r³.
  const double k_hl = coef.higher_order;
  auto standard = [c, re](double r2) { return c * weightFromSquared(r2, re); };
  auto higher_order = [k_hl](double r2) { return k_hl / (r2 * std::sqrt(r2)); };
  auto fill = [&](auto store, auto entry_of) {
    parallelFor(n, [&](std::size_t row) {
      const std::size_t i = static_cast<std::size_t>(particle_of[row]);
      const Vec<Dim> xi = x[i];
      std::uint32_t k = a.start[row];
      double diag = shift + (penalty != nullptr ? (*penalty)[i] : 0.0);
      for (const auto* j = nl.begin(i); j != nl.end(i); ++j) {
        if (kind[*j] == Kind::dummy) continue;
        const double r2 = (x[*j] - xi).squaredNorm();
        if (!inSupport(r2, re)) continue;
        const double e = entry_of(r2);
        const std::int32_t u = unknown[*j];
        if (u >= 0) {
          const float entry = static_cast<float>(e);
          diag += static_cast<double>(entry);
          store(k, u, row);
          val[k] = -entry;
          ++k;
        } else {
          diag += e;
        }
      }
      a.diag[row] = diag;
    });
  };
  auto fill_with = [&](auto store) {
    if (k_hl > 0.0)
      fill(store, higher_order);
    else
      fill(store, standard);
  };
  if (a.wide) {
    std::int32_t* const col = a.col_wide.data();
    fill_with([col](std::uint32_t k, std::int32_t u, std::size_t) { col[k] = u; });
  } else {
    std::int16_t* const offset = a.offset.data();
    fill_with([offset](std::uint32_t k, std::int32_t u, std::size_t row) {
      offset[k] = static_cast<std::int16_t>(u - static_cast<std::int32_t>(row));
    });
  }
}

CgResult solveCg(const CsrMatrix& a, const std::vector<double>& b, std::vector<double>& x,
                 double tolerance, int max_iterations, PpePreconditioner preconditioner,
                 CgWorkspace& work, const CoarseCorrection* coarse) {
  const std::size_t n = a.rows;
  CgResult result;
  x.resize(n, 0.0);
  const double b_norm = std::sqrt(deterministicSum(n, [&](std::size_t i) { return b[i] * b[i]; }));
  if (n == 0 || b_norm == 0.0) {
    std::fill(x.begin(), x.end(), 0.0);
    result.converged = true;
    return result;
  }
  auto& r = work.r;
  auto& z = work.z;
  auto& q = work.q;
  auto& d = work.d;
  auto& inv = work.inv_diag;
  r.resize(n);
  z.resize(n);
  q.resize(n);
  d.resize(n);
  inv.resize(n);
  const bool jacobi = preconditioner != PpePreconditioner::none;
  const bool two_level = coarse != nullptr && coarse->ready();
  parallelFor(n, [&](std::size_t i) { inv[i] = jacobi ? 1.0 / a.diag[i] : 1.0; });

  a.multiply(x, q);
  parallelFor(n, [&](std::size_t i) {
    r[i] = b[i] - q[i];
    z[i] = inv[i] * r[i];
  });
  if (two_level) coarse->addTo(r, z);
  parallelFor(n, [&](std::size_t i) { d[i] = z[i]; });
  double rz = deterministicSum(n, [&](std::size_t i) { return r[i] * z[i]; });
  double r_norm = std::sqrt(deterministicSum(n, [&](std::size_t i) { return r[i] * r[i]; }));
  const double target = tolerance * b_norm;
  int it = 0;
  // Three fused passes per iteration (q = A d with d·q; the x, r, z updates with r·z and
  // r·r; the new direction) instead of six loops and reductions.
  while (r_norm > target && it < max_iterations) {
    const auto dq = blockedSums<1>(n, [&](std::size_t lo, std::size_t hi) {
      double s = 0.0;
      for (std::size_t i = lo; i < hi; ++i) {
        const double qi = a.rowTimes(i, d);
        q[i] = qi;
        s += d[i] * qi;
      }
      return std::array<double, 1>{s};
    });
    const double alpha = rz / dq[0];
    const auto sums = blockedSums<2>(n, [&](std::size_t lo, std::size_t hi) {
      double rz_block = 0.0, rr_block = 0.0;
      for (std::size_t i = lo; i < hi; ++i) {
        x[i] += alpha * d[i];
        const double ri = r[i] - alpha * q[i];
        const double zi = inv[i] * ri;
        r[i] = ri;
        z[i] = zi;
        rz_block += ri * zi;
        rr_block += ri * ri;
      }
      return std::array<double, 2>{rz_block, rr_block};
    });
    // z holds the Jacobi part D⁻¹ r; the coarse part enters r·z through (R r)·x_c and the new
    // direction through x_c[aggregate]: two passes over the rows fewer than adding it to z.
    const double rz_new = two_level ? sums[0] + coarse->solve(r) : sums[0];
    r_norm = std::sqrt(sums[1]);
    const double beta = rz_new / rz;
    rz = rz_new;
    if (two_level) {
      parallelFor(n, [&](std::size_t i) { d[i] = z[i] + coarse->correction(i) + beta * d[i]; });
    } else {
      parallelFor(n, [&](std::size_t i) { d[i] = z[i] + beta * d[i]; });
    }
    ++it;
  }
  result.iterations = it;
  result.residual = r_norm / b_norm;
  result.converged = r_norm <= target;
  return result;
}

void CoarseCorrection::setup(const CsrMatrix& a, const std::vector<std::int32_t>& aggregate_of,
                             const std::vector<std::int32_t>& members,
                             const std::vector<std::uint32_t>& member_start) {
  std::vector<std::int32_t> of = aggregate_of, rows = members;
  std::vector<std::uint32_t> start = member_start;
  setupSwapping(a, of, rows, start);
}

void CoarseCorrection::setupSwapping(const CsrMatrix& a, std::vector<std::int32_t>& aggregate_of,
                                     std::vector<std::int32_t>& members,
                                     std::vector<std::uint32_t>& member_start) {
  aggregate_of_.swap(aggregate_of);
  members_.swap(members);
  member_start_.swap(member_start);
  const std::size_t aggregates = member_start_.size() - 1;
  // A_c = R A Rᵀ: row a sums A_ij over the rows i of aggregate a, by column aggregate. An
  // aggregate couples to a few neighbouring cells only, so a short list per row is enough;
  // each row is summed in a fixed order by one thread: deterministic.
  // slot[b] is where aggregate b sits in the row being summed (−1: not yet), one table per
  // thread, reset after each row: O(1) per non-zero instead of a search of the row.
  rows_.resize(aggregates);
  parallelFor(aggregates, [&](std::size_t g) {
    thread_local std::vector<std::int32_t> slot;
    if (slot.size() < aggregates) slot.assign(aggregates, -1);
    auto& row = rows_[g];
    row.clear();
    auto add = [&](std::int32_t b, double v) {
      std::int32_t& s = slot[static_cast<std::size_t>(b)];
      if (s < 0) {
        s = static_cast<std::int32_t>(row.size());
        row.emplace_back(b, 0.0);
      }
      row[static_cast<std::size_t>(s)].second += v;
    };
    for (std::uint32_t m = member_start_[g]; m < member_start_[g + 1]; ++m) {
      const std::size_t i = static_cast<std::size_t>(members_[m]);
      add(static_cast<std::int32_t>(g), a.diag[i]);
      for (std::uint32_t k = a.start[i]; k < a.start[i + 1]; ++k)
        add(aggregate_of_[static_cast<std::size_t>(a.column(i, k))], static_cast<double>(a.val[k]));
    }
    for (const auto& entry : row) slot[static_cast<std::size_t>(entry.first)] = -1;
    std::sort(row.begin(), row.end());
  });
  Eigen::SparseMatrix<double>& ac = ac_;
  ac.resize(static_cast<Eigen::Index>(aggregates), static_cast<Eigen::Index>(aggregates));
  std::size_t nnz = 0;
  for (const auto& row : rows_) nnz += row.size();
  ac.reserve(static_cast<Eigen::Index>(nnz));
  // A_c is symmetric: row g is column g of the column-major matrix.
  for (std::size_t g = 0; g < aggregates; ++g) {
    ac.startVec(static_cast<Eigen::Index>(g));
    for (const auto& [b, v] : rows_[g]) ac.insertBack(b, static_cast<Eigen::Index>(g)) = v;
  }
  ac.finalize();
  factorise();
}

void CoarseCorrection::factorise() {
  Eigen::SparseMatrix<double>& ac = ac_;
  const std::size_t aggregates = static_cast<std::size_t>(ac.rows());
  const std::size_t nnz = static_cast<std::size_t>(ac.nonZeros());
  // The ordering and symbolic analysis depend only on the pattern, which stays the same over
  // most steps (particles move ~10⁻³ l0 a step): redo them only when it changes. Same pattern,
  // same ordering, so the factor is the one compute() would give.
  const auto* outer = ac.outerIndexPtr();
  const auto* inner = ac.innerIndexPtr();
  const bool same_pattern = analysed_ && pattern_outer_.size() == aggregates + 1 &&
                            pattern_inner_.size() == nnz &&
                            std::equal(outer, outer + aggregates + 1, pattern_outer_.begin()) &&
                            std::equal(inner, inner + nnz, pattern_inner_.begin());
  if (!same_pattern) {
    llt_.analyzePattern(ac);
    pattern_outer_.assign(outer, outer + aggregates + 1);
    pattern_inner_.assign(inner, inner + nnz);
    analysed_ = llt_.info() == Eigen::Success;
  }
  llt_.factorize(ac);
  ready_ = llt_.info() == Eigen::Success;
  rc_.resize(static_cast<Eigen::Index>(aggregates));
  // One slot more, always 0: the correction of rows in no aggregate (reassign()).
  xc_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(aggregates) + 1);
}

void CoarseCorrection::reassign(const std::vector<std::int32_t>& aggregate_of,
                                const std::vector<std::int32_t>& members,
                                const std::vector<std::uint32_t>& member_start) {
  std::vector<std::int32_t> of = aggregate_of, rows = members;
  std::vector<std::uint32_t> start = member_start;
  reassignSwapping(of, rows, start);
}

void CoarseCorrection::reassignSwapping(std::vector<std::int32_t>& aggregate_of,
                                        std::vector<std::int32_t>& members,
                                        std::vector<std::uint32_t>& member_start) {
  if (member_start.size() != aggregates() + 1)
    throw std::logic_error("CoarseCorrection::reassign: the aggregates of a different setup");
  aggregate_of_.swap(aggregate_of);
  members_.swap(members);
  member_start_.swap(member_start);
}

void CoarseCorrection::saveOperator(std::vector<std::int32_t>& outer,
                                    std::vector<std::int32_t>& inner,
                                    std::vector<double>& values) const {
  const auto columns = static_cast<std::size_t>(ac_.cols());
  const auto nnz = static_cast<std::size_t>(ac_.nonZeros());
  outer.assign(ac_.outerIndexPtr(), ac_.outerIndexPtr() + columns + 1);
  inner.assign(ac_.innerIndexPtr(), ac_.innerIndexPtr() + nnz);
  values.assign(ac_.valuePtr(), ac_.valuePtr() + nnz);
}

void CoarseCorrection::restoreOperator(const std::vector<std::int32_t>& outer,
                                       const std::vector<std::int32_t>& inner,
                                       const std::vector<double>& values) {
  const auto columns = static_cast<Eigen::Index>(outer.empty() ? 0 : outer.size() - 1);
  ac_ = Eigen::Map<const Eigen::SparseMatrix<double>>(columns, columns,
                                                      static_cast<Eigen::Index>(values.size()),
                                                      outer.data(), inner.data(), values.data());
  factorise();
}

double CoarseCorrection::solve(const std::vector<double>& r) const {
  const std::size_t aggregates = member_start_.size() - 1;
  parallelFor(aggregates, [&](std::size_t g) {
    double s = 0.0;
    for (std::uint32_t m = member_start_[g]; m < member_start_[g + 1]; ++m)
      s += r[static_cast<std::size_t>(members_[m])];
    rc_[static_cast<Eigen::Index>(g)] = s;
  });
  const auto m = static_cast<Eigen::Index>(aggregates);
  xc_.head(m) = llt_.solve(rc_);
  return rc_.dot(xc_.head(m));  // Eigen's fixed-order dot product: independent of the thread count
}

void CoarseCorrection::addTo(const std::vector<double>& r, std::vector<double>& z) const {
  solve(r);
  parallelFor(r.size(), [&](std::size_t i) { z[i] += correction(i); });
}

template std::size_t numberUnknowns<2>(const Particles<2>&, std::vector<std::int32_t>&,
                                       std::vector<std::int32_t>&);
template std::size_t numberUnknowns<3>(const Particles<3>&, std::vector<std::int32_t>&,
                                       std::vector<std::int32_t>&);
template void assemblePpeMatrix<2>(const Particles<2>&, const NeighborList<2>&,
                                   const std::vector<std::int32_t>&,
                                   const std::vector<std::int32_t>&, const PpeCoefficients&,
                                   CsrMatrix&, std::int64_t);
template void assemblePpeMatrix<3>(const Particles<3>&, const NeighborList<3>&,
                                   const std::vector<std::int32_t>&,
                                   const std::vector<std::int32_t>&, const PpeCoefficients&,
                                   CsrMatrix&, std::int64_t);

}  // namespace greenmps
