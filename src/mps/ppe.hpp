// The pressure Poisson equation with the TCPI source and artificial compressibility
// (paper Eq. 6), assembled as a symmetric positive definite CSR matrix, and its
// Jacobi-preconditioned conjugate-gradient solve with warm start.
#pragma once

#include <Eigen/SparseCholesky>
#include <cstdint>
#include <string>
#include <vector>

#include "mps/method.hpp"
#include "mps/neighbors.hpp"
#include "mps/particles.hpp"

namespace greenmps {

/// Square sparse matrix A = D + L + Lᵀ: the diagonal D in double, the off-diagonal entries
/// in float (`col`/`val`, compressed rows, both triangles). The diagonal is the shift plus
/// the magnitudes of the entries as stored (and, for neighbours with P = 0 on the free
/// surface, which have no entry, their weights in double), so a row without such neighbours
/// sums to exactly the shift: the float entries are a Laplacian with weights perturbed by at
/// most 2⁻²⁴ relative (docs/performance.md), not a perturbation of the compressibility.
/// Columns are stored as 16-bit offsets from the row when every |column − row| fits (the
/// particles are sorted by cell, so a neighbour's unknown is a few lines of cells away),
/// else as 32-bit columns (`wide`). The SpMV streams 6 bytes per off-diagonal entry
/// (8 when wide) instead of 12 for a double CSR.
struct CsrMatrix {
  std::size_t rows = 0;
  std::vector<std::uint32_t> start;    // rows + 1, into the entries
  bool wide = false;                   // columns in col_wide, not offset
  std::vector<std::int16_t> offset;    // column − row of each off-diagonal entry (!wide)
  std::vector<std::int32_t> col_wide;  // column of each off-diagonal entry (wide)
  std::vector<float> val;              // off-diagonal values
  std::vector<double> diag;

  static constexpr std::int64_t kMaxOffset = 32767;
  std::size_t entries() const { return val.size(); }
  /// Column of entry k of row i.
  std::int32_t column(std::size_t i, std::uint32_t k) const {
    return wide ? col_wide[k] : static_cast<std::int32_t>(i) + offset[k];
  }
  /// y = A x, rows in parallel.
  void multiply(const std::vector<double>& x, std::vector<double>& y) const;
  /// (A x)_i, the entries summed in the same order whichever way the columns are stored.
  /// Four partial sums (entries k ≡ 0, 1, 2, 3 mod 4 from the row's start) break the chain
  /// of dependent additions; they are combined in a fixed order.
  double rowTimes(std::size_t i, const std::vector<double>& x) const {
    const std::uint32_t begin = start[i], end = start[i + 1];
    if (!wide) {
      const double* xi = x.data() + i;
      return diag[i] * x[i] + sum4(begin, end, [&](std::uint32_t k) { return xi[offset[k]]; });
    }
    return diag[i] * x[i] + sum4(begin, end, [&](std::uint32_t k) {
             return x[static_cast<std::size_t>(col_wide[k])];
           });
  }

 private:
  template <class X>
  double sum4(std::uint32_t begin, std::uint32_t end, X&& xk) const {
    double s[4] = {0.0, 0.0, 0.0, 0.0};
    std::uint32_t k = begin;
    for (; k + 4 <= end; k += 4)
      for (int m = 0; m < 4; ++m) s[m] += static_cast<double>(val[k + m]) * xk(k + m);
    for (int m = 0; k < end; ++k, ++m) s[m] += static_cast<double>(val[k]) * xk(k);
    return (s[0] + s[1]) + (s[2] + s[3]);
  }

 public:
};

struct PpeCoefficients {
  double re_large = 0.0;  // [m]
  double lambda0 = 0.0;   // large-radius λ0 [m²]
  double pnd0_large = 0.0;
  double compressibility = 0.0;  // α_c ρ / Δt²  [1/m²], the diagonal shift
  // > 0: method.ppe_laplacian = "higher-order", the pair's entry K / r³ with
  // K = 2d / Σ_lattice 1/r [m]; 0: the standard c w.
  double higher_order = 0.0;
  // Added to particle i's diagonal when set (method.surface_band's penalty) [1/m²].
  const std::vector<double>* penalty = nullptr;
};

/// Which particles carry a pressure unknown: fluid and wall particles that are not free
/// surface (free surface: P = 0, Dirichlet; dummy: no equation). Returns the count and
/// fills `unknown_of` (−1 where none) and `particle_of`.
template <int Dim>
std::size_t numberUnknowns(const Particles<Dim>& p, std::vector<std::int32_t>& unknown_of,
                           std::vector<std::int32_t>& particle_of);

/// Assembles A = −(⟨∇²⟩ − α_c ρ/Δt²) over the unknowns, i.e. for row i
///   A_ii = c Σ_{j ∈ fluid ∪ wall} w_ij + α_c ρ/Δt²,   A_ij = −c w_ij (j an unknown),
/// with c = 2d / (λ0 pnd0) (with coef.higher_order = K: K / r_ij³ in place of c w_ij).
/// Dummy neighbours are left out of the Laplacian; free-surface
/// neighbours enter only the diagonal (P_j = 0). Symmetric since w_ij = w_ji, positive
/// definite since the shift is > 0 and the rest is diagonally dominant. Columns are stored
/// as offsets when every |column − row| ≤ max_offset (at most CsrMatrix::kMaxOffset; a
/// smaller value lets tests force the wide storage).
template <int Dim>
void assemblePpeMatrix(const Particles<Dim>& p, const NeighborList<Dim>& nl,
                       const std::vector<std::int32_t>& unknown_of,
                       const std::vector<std::int32_t>& particle_of, const PpeCoefficients& coef,
                       CsrMatrix& a, std::int64_t max_offset = CsrMatrix::kMaxOffset);

struct CgResult {
  int iterations = 0;
  double residual = 0.0;  // ‖b − A x‖ / ‖b‖ at exit (0 when b = 0)
  bool converged = false;
};

/// Workspace reused between solves (no allocation inside the time step once sized).
struct CgWorkspace {
  std::vector<double> r, z, q, d, inv_diag;
};

/// The coarse part of the two-level additive preconditioner M⁻¹ = D⁻¹ + Rᵀ A_c⁻¹ R, where R
/// sums the unknowns of each aggregate (piecewise-constant restriction) and A_c = R A Rᵀ is
/// factorised exactly (Eigen's sparse Cholesky, serial, hence deterministic). Both terms are
/// SPD, so M is a valid CG preconditioner; the coarse term removes the slow, smooth error
/// modes that Jacobi alone needs ~√κ iterations for.
class CoarseCorrection {
 public:
  /// aggregate_of[row] in [0, aggregates) for every row of a; every aggregate non-empty.
  /// `members` lists the rows of each aggregate contiguously, `member_start` (aggregates + 1)
  /// where each aggregate's rows begin.
  void setup(const CsrMatrix& a, const std::vector<std::int32_t>& aggregate_of,
             const std::vector<std::int32_t>& members,
             const std::vector<std::uint32_t>& member_start);
  /// Keeps A_c and its factor from the last setup() (or restoreOperator()) and takes a new
  /// restriction R for the rows of a later matrix: aggregate_of[row] in [0, aggregates()],
  /// where aggregates() marks a row in no aggregate (its coarse correction is 0), and
  /// `members` / `member_start` (aggregates() + 1 entries) list the other rows. For any R and
  /// any SPD A_c the preconditioner D⁻¹ + Rᵀ A_c⁻¹ R stays SPD: an operator from a few steps
  /// earlier (particles moved ~10⁻³ l0 a step) costs at most a few iterations, never
  /// correctness.
  void reassign(const std::vector<std::int32_t>& aggregate_of,
                const std::vector<std::int32_t>& members,
                const std::vector<std::uint32_t>& member_start);
  /// setup() and reassign() taking the three vectors' contents by swapping: the caller gets
  /// the previous ones back, as scratch of the right capacity (no copy, no second set of
  /// these arrays in memory, no allocation once sized).
  void setupSwapping(const CsrMatrix& a, std::vector<std::int32_t>& aggregate_of,
                     std::vector<std::int32_t>& members, std::vector<std::uint32_t>& member_start);
  void reassignSwapping(std::vector<std::int32_t>& aggregate_of, std::vector<std::int32_t>& members,
                        std::vector<std::uint32_t>& member_start);
  /// A_c as compressed columns (symmetric, both triangles), for a checkpoint.
  void saveOperator(std::vector<std::int32_t>& outer, std::vector<std::int32_t>& inner,
                    std::vector<double>& values) const;
  /// Factorises a saved A_c (the same factor as the setup() that computed it); reassign()
  /// then gives the restriction.
  void restoreOperator(const std::vector<std::int32_t>& outer,
                       const std::vector<std::int32_t>& inner, const std::vector<double>& values);
  std::size_t aggregates() const { return static_cast<std::size_t>(ac_.rows()); }
  /// Solves A_c x_c = R r and returns (R r)·x_c, which is rᵀ (Rᵀ A_c⁻¹ R r): the coarse term's
  /// share of rᵀ M⁻¹ r, so CG needs no pass over the rows for it. R r is gathered per
  /// aggregate in parallel, each aggregate's rows summed in increasing order.
  double solve(const std::vector<double>& r) const;
  /// (Rᵀ x_c)_i of the last solve().
  double correction(std::size_t row) const { return xc_[aggregate_of_[row]]; }  // xc_ ends in 0
  /// z += Rᵀ A_c⁻¹ R r.
  void addTo(const std::vector<double>& r, std::vector<double>& z) const;
  bool ready() const { return ready_; }

 private:
  std::vector<std::int32_t> aggregate_of_, members_;
  std::vector<std::uint32_t> member_start_;
  mutable Eigen::VectorXd xc_;
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> llt_;
  std::vector<std::vector<std::pair<std::int32_t, double>>> rows_;  // A_c by aggregate
  Eigen::SparseMatrix<double> ac_;
  std::vector<int> pattern_outer_, pattern_inner_;  // A_c's pattern of the last analysis
  bool analysed_ = false;
  mutable Eigen::VectorXd rc_;
  bool ready_ = false;
  void factorise();
};

/// Preconditioned CG for SPD A; x holds the initial guess (warm start) and the result.
/// Stops when ‖r‖ ≤ tol ‖b‖. Jacobi unless `preconditioner` is none; two_level adds `coarse`.
CgResult solveCg(const CsrMatrix& a, const std::vector<double>& b, std::vector<double>& x,
                 double tolerance, int max_iterations, PpePreconditioner preconditioner,
                 CgWorkspace& work, const CoarseCorrection* coarse = nullptr);

}  // namespace greenmps
