// PPE assembly (paper Eq. 6) and a deterministic Jacobi-PCG. Written by hand rather than
// with Eigen's ConjugateGradient: Eigen's sparse CG reductions are serial, while here every
// kernel (SpMV, dot products, vector updates) runs on all threads with block-ordered sums,
// so the solve is both parallel and bit-identical for any thread count.
#include "ppe.hpp"

#include <cmath>

#include "kernel.hpp"
#include "parallel.hpp"

namespace greenmps {

void CsrMatrix::multiply(const std::vector<double>& x, std::vector<double>& y) const {
  y.resize(rows);
  parallelFor(rows, [&](std::size_t i) {
    double s = 0.0;
    for (std::uint32_t k = start[i]; k < start[i + 1]; ++k) s += val[k] * x[col[k]];
    y[i] = s;
  });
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
                       CsrMatrix& a) {
  const std::size_t n = particle_of.size();
  const double c = 2.0 * Dim / (coef.lambda0 * coef.pnd0_large);
  const double re = coef.re_large;
  a.rows = n;
  a.start.assign(n + 1, 0);
  a.diag.resize(n);
  // Pass 1: row lengths (diagonal + unknown neighbours within r_e).
  parallelFor(n, [&](std::size_t row) {
    const std::size_t i = static_cast<std::size_t>(particle_of[row]);
    std::uint32_t count = 1;
    for (const auto* j = nl.begin(i); j != nl.end(i); ++j) {
      if (unknown_of[*j] < 0) continue;
      if ((p.position[*j] - p.position[i]).squaredNorm() < re * re) ++count;
    }
    a.start[row + 1] = count;
  });
  for (std::size_t row = 0; row < n; ++row) a.start[row + 1] += a.start[row];
  a.col.resize(a.start[n]);
  a.val.resize(a.start[n]);
  // Pass 2: values; the diagonal first in each row.
  parallelFor(n, [&](std::size_t row) {
    const std::size_t i = static_cast<std::size_t>(particle_of[row]);
    std::uint32_t k = a.start[row];
    const std::uint32_t k_diag = k++;
    double diag = coef.compressibility;
    for (const auto* j = nl.begin(i); j != nl.end(i); ++j) {
      if (p.kind[*j] == Kind::dummy) continue;
      const double w = weight((p.position[*j] - p.position[i]).norm(), re);
      if (w <= 0.0) continue;
      diag += c * w;
      if (unknown_of[*j] >= 0) {
        a.col[k] = unknown_of[*j];
        a.val[k] = -c * w;
        ++k;
      }
    }
    a.col[k_diag] = static_cast<std::int32_t>(row);
    a.val[k_diag] = diag;
    a.diag[row] = diag;
  });
}

CgResult solveCg(const CsrMatrix& a, const std::vector<double>& b, std::vector<double>& x,
                 double tolerance, int max_iterations, const std::string& preconditioner,
                 CgWorkspace& work) {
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
  const bool jacobi = preconditioner == "jacobi";
  parallelFor(n, [&](std::size_t i) { inv[i] = jacobi ? 1.0 / a.diag[i] : 1.0; });

  a.multiply(x, q);
  parallelFor(n, [&](std::size_t i) {
    r[i] = b[i] - q[i];
    z[i] = inv[i] * r[i];
    d[i] = z[i];
  });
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
        double qi = 0.0;
        for (std::uint32_t k = a.start[i]; k < a.start[i + 1]; ++k) qi += a.val[k] * d[a.col[k]];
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
    const double rz_new = sums[0];
    r_norm = std::sqrt(sums[1]);
    const double beta = rz_new / rz;
    rz = rz_new;
    parallelFor(n, [&](std::size_t i) { d[i] = z[i] + beta * d[i]; });
    ++it;
  }
  result.iterations = it;
  result.residual = r_norm / b_norm;
  result.converged = r_norm <= target;
  return result;
}

template std::size_t numberUnknowns<2>(const Particles<2>&, std::vector<std::int32_t>&,
                                       std::vector<std::int32_t>&);
template std::size_t numberUnknowns<3>(const Particles<3>&, std::vector<std::int32_t>&,
                                       std::vector<std::int32_t>&);
template void assemblePpeMatrix<2>(const Particles<2>&, const NeighborList<2>&,
                                   const std::vector<std::int32_t>&,
                                   const std::vector<std::int32_t>&, const PpeCoefficients&,
                                   CsrMatrix&);
template void assemblePpeMatrix<3>(const Particles<3>&, const NeighborList<3>&,
                                   const std::vector<std::int32_t>&,
                                   const std::vector<std::int32_t>&, const PpeCoefficients&,
                                   CsrMatrix&);

}  // namespace greenmps
