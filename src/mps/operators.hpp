// MPS operators as free functions over Verlet lists (paper Eq. 2–5, SPEC §2).
// Each gathers from the neighbours of i and writes only entry i.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "mps/kernel.hpp"
#include "mps/neighbors.hpp"
#include "mps/parallel.hpp"
#include "mps/particles.hpp"

namespace greenmps {

/// pnd_i = Σ_j w(|r_ij|, r_e) over all neighbours (fluid, wall, dummy), for fluid and wall i.
template <int Dim>
void computePnd(const Particles<Dim>& p, const NeighborList<Dim>& nl, double re,
                std::vector<double>& pnd) {
  pnd.resize(p.size());
  const NeighborRows rows = nl.within(re);
  parallelFor(p.size(), [&](std::size_t i) {
    double s = 0.0;
    for (const auto* j = rows.begin(i); j != rows.end(i); ++j)
      s += weightFromSquared((p.position[*j] - p.position[i]).squaredNorm(), re);
    pnd[i] = s;
  });
}

/// computePnd and, in the same pass over the rows, ⟨∇·u⟩_i (divergenceAt's sum, in the same
/// order, so both are bit-identical to the separate passes) for every particle that is not
/// a dummy: store(i, div). One read of the neighbours' positions for the two sums.
template <int Dim, typename Store>
void computePndAndDivergence(const Particles<Dim>& p, const NeighborList<Dim>& nl, double re,
                             double pnd0, const std::vector<Vec<Dim>>& u, std::vector<double>& pnd,
                             Store store) {
  pnd.resize(p.size());
  const NeighborRows rows = nl.within(re);
  parallelFor(p.size(), [&](std::size_t i) {
    double s = 0.0;
    double d = 0.0;
    const Vec<Dim> xi = p.position[i];
    // A copy on purpose: the inner loop reads it from registers, not through u.
    // NOLINTNEXTLINE(performance-unnecessary-copy-initialization)
    const Vec<Dim> ui = u[i];
    for (const auto* j = rows.begin(i); j != rows.end(i); ++j) {
      const Vec<Dim> r = p.position[*j] - xi;
      const double r2 = r.squaredNorm();
      const double w = weightFromSquared(r2, re);
      s += w;
      if (w > 0.0) d += (u[*j] - ui).dot(r) * w / r2;
    }
    pnd[i] = s;
    if (p.kind[i] != Kind::dummy) store(i, Dim / pnd0 * d);  // dummies get no equation
  });
}

/// NPCD free-surface detection (Tsukamoto, Cheng & Motezuki 2016) with the corrected
/// centroid deviation of SPEC §2:  σ_i = ‖Σ_j w_ij r_ij‖ / Σ_j w_ij.
/// i is free surface if pnd_i < β pnd0 and (σ_i > δ l0 or N_i ≤ 4). Sets p.surface.
/// wall_by_pnd: wall particles by pnd_i < β pnd0 alone. hysteresis h > 0: a particle that
/// p.surface marks already keeps the mark while pnd_i < (β + h) pnd0 and σ_i > (δ − h) l0.
template <int Dim>
std::size_t detectFreeSurface(Particles<Dim>& p, const NeighborList<Dim>& nl,
                              const std::vector<double>& pnd, double re, double pnd0, double beta,
                              double delta_l0, bool wall_by_pnd = false, double hysteresis = 0.0,
                              double l0 = 0.0) {
  const NeighborRows rows = nl.within(re);
  parallelFor(p.size(), [&](std::size_t i) {
    std::uint8_t s = 0;
    const bool was = hysteresis > 0.0 && p.surface[i] != 0;
    const double b = was ? beta + hysteresis : beta;
    const double dl = was ? delta_l0 - hysteresis * l0 : delta_l0;
    if (wall_by_pnd && p.kind[i] == Kind::wall) {
      s = pnd[i] < b * pnd0 ? 1 : 0;
    } else if (p.kind[i] != Kind::dummy && pnd[i] < b * pnd0) {
      Vec<Dim> centroid = Vec<Dim>::Zero();
      double sum_w = 0.0;
      int count = 0;
      for (const auto* j = rows.begin(i); j != rows.end(i); ++j) {
        const Vec<Dim> r = p.position[*j] - p.position[i];
        const double w = weightFromSquared(r.squaredNorm(), re);
        if (w <= 0.0) continue;
        centroid += w * r;
        sum_w += w;
        ++count;
      }
      const double sigma = sum_w > 0.0 ? centroid.norm() / sum_w : 0.0;
      s = (count <= 4 || sigma > dl) ? 1 : 0;
    }
    p.surface[i] = s;
  });
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) n += (p.kind[i] == Kind::fluid && p.surface[i]);
  return n;
}

/// method.surface_band = ε: the NPCD pnd threshold as a band. Called after detectFreeSurface
/// at (β + ε): a marked particle (fluid or wall) with pnd_i > (β − ε) pnd0 is unmarked, so it
/// keeps an equation, and gets penalty_i = stiffness s/(1 − s), s = (β + ε − pnd_i/pnd0)/(2ε)
/// in (0, 1), to be added to its PPE diagonal: its pressure goes from the solved value
/// (s → 0, the band's top) to the Dirichlet 0 (s → 1) continuously as its pnd falls through
/// the band, where the sharp test switches it in one step. Every other particle's penalty is
/// 0. Returns the fluid particles still marked.
template <int Dim>
std::size_t relaxSurfaceBand(Particles<Dim>& p, const std::vector<double>& pnd, double pnd0,
                             double beta, double band, double stiffness,
                             std::vector<double>& penalty) {
  penalty.resize(p.size());
  parallelFor(p.size(), [&](std::size_t i) {
    penalty[i] = 0.0;
    const double ratio = pnd[i] / pnd0;
    if (p.surface[i] == 0 || ratio <= beta - band) return;
    // Clamped to [0, 1): within a few ulps of the band's edges the rounded s can fall
    // outside it, which would make the penalty negative or infinite.
    const double s = std::max(0.0, (beta + band - ratio) / (2.0 * band));
    if (s >= 1.0) return;  // at the bottom edge: Dirichlet, the limit of s → 1
    penalty[i] = stiffness * s / (1.0 - s);
    p.surface[i] = 0;
  });
  std::size_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) n += (p.kind[i] == Kind::fluid && p.surface[i]);
  return n;
}

/// Centroid deviation σ_i alone (exposed for tests and diagnostics).
template <int Dim>
double centroidDeviation(const Particles<Dim>& p, const NeighborList<Dim>& nl, std::size_t i,
                         double re) {
  Vec<Dim> centroid = Vec<Dim>::Zero();
  double sum_w = 0.0;
  const NeighborRows rows = nl.within(re);
  for (const auto* j = rows.begin(i); j != rows.end(i); ++j) {
    const Vec<Dim> r = p.position[*j] - p.position[i];
    const double w = weightFromSquared(r.squaredNorm(), re);
    centroid += w * r;
    sum_w += w;
  }
  return sum_w > 0.0 ? centroid.norm() / sum_w : 0.0;
}

/// ⟨∇²φ⟩_i = (2d / (λ0 pnd0)) Σ_j (φ_j − φ_i) w_ij   (paper Eq. 3), for a vector field.
/// Fixed particles carry their (zero) velocity: a no-slip wall.
template <int Dim>
void laplacianVector(const Particles<Dim>& p, const NeighborList<Dim>& nl,
                     const std::vector<Vec<Dim>>& phi, double re, double lambda0, double pnd0,
                     std::vector<Vec<Dim>>& out) {
  const double c = 2.0 * Dim / (lambda0 * pnd0);
  out.resize(p.size());
  const NeighborRows rows = nl.within(re);
  parallelFor(p.size(), [&](std::size_t i) {
    Vec<Dim> s = Vec<Dim>::Zero();
    if (p.kind[i] == Kind::fluid) {
      for (const auto* j = rows.begin(i); j != rows.end(i); ++j) {
        const double w = weightFromSquared((p.position[*j] - p.position[i]).squaredNorm(), re);
        s += w * (phi[*j] - phi[i]);
      }
    }
    out[i] = c * s;
  });
}

/// ⟨∇·u⟩_i = (d / pnd0) Σ_j (u_j − u_i)·r_ij w_ij / |r_ij|²   (paper Eq. 3).
template <int Dim>
double divergenceAt(const Particles<Dim>& p, const NeighborList<Dim>& nl,
                    const std::vector<Vec<Dim>>& u, std::size_t i, double re, double pnd0) {
  double s = 0.0;
  const NeighborRows rows = nl.within(re);
  for (const auto* j = rows.begin(i); j != rows.end(i); ++j) {
    const Vec<Dim> r = p.position[*j] - p.position[i];
    const double r2 = r.squaredNorm();
    const double w = weightFromSquared(r2, re);
    if (w > 0.0) s += (u[*j] - u[i]).dot(r) * w / r2;
  }
  return Dim / pnd0 * s;
}

/// (d / pnd0) Σ_j φ_ij r_ij w_ij / |r_ij|² with φ_ij = phi_ij(j): the MPS gradient sum
/// (paper Eq. 3) that gradientAt and concentrationGradientAt share.
template <int Dim, typename PhiIJ>
Vec<Dim> gradientSum(const Particles<Dim>& p, const NeighborList<Dim>& nl, std::size_t i, double re,
                     double pnd0, PhiIJ phi_ij) {
  Vec<Dim> s = Vec<Dim>::Zero();
  const NeighborRows rows = nl.within(re);
  for (const auto* j = rows.begin(i); j != rows.end(i); ++j) {
    const Vec<Dim> r = p.position[*j] - p.position[i];
    const double r2 = r.squaredNorm();
    const double w = weightFromSquared(r2, re);
    if (w > 0.0) s += phi_ij(*j) * w / r2 * r;
  }
  return Dim / pnd0 * s;
}

/// The concentration gradient of particle shifting, ⟨∇C⟩_i = (d / pnd0) Σ_j r_ij w_ij / |r_ij|²
/// over every neighbour (fluid, wall, dummy: those the pnd counts). Zero where the
/// neighbourhood is a full regular lattice; it points to where the particles are denser.
template <int Dim>
Vec<Dim> concentrationGradientAt(const Particles<Dim>& p, const NeighborList<Dim>& nl,
                                 std::size_t i, double re, double pnd0) {
  return gradientSum(p, nl, i, re, pnd0, [](std::int32_t) { return 1.0; });
}

/// ⟨∇φ⟩_i = (d / pnd0) Σ_j φ_ij r_ij w_ij / |r_ij|² for a scalar field, with φ_ij = φ_j − φ_i
/// (paper Eq. 3). Used by the tests on lattice fields; the pressure gradient is in solver.
template <int Dim>
Vec<Dim> gradientAt(const Particles<Dim>& p, const NeighborList<Dim>& nl,
                    const std::vector<double>& phi, std::size_t i, double re, double pnd0) {
  return gradientSum(p, nl, i, re, pnd0, [&](std::int32_t j) { return phi[j] - phi[i]; });
}

/// The gradient's correction matrix (Khayyer & Gotoh; Randles & Libersky's normalisation) from
/// the moment M_i = (d / pnd0) Σ_j w_ij r_ij ⊗ r_ij / |r_ij|² over the neighbours the gradient
/// sums: M_i⁻¹ where M_i's smallest eigenvalue is at least `min_eigenvalue`, else the identity
/// (a neighbourhood too one-sided to correct: a splash particle). M_i is the identity on a full
/// regular lattice, so there the corrected gradient is the plain one.
template <int Dim>
Eigen::Matrix<double, Dim, Dim> gradientCorrection(const Eigen::Matrix<double, Dim, Dim>& moment,
                                                   double min_eigenvalue) {
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  Eigen::SelfAdjointEigenSolver<Mat> eig;
  eig.computeDirect(moment, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues().minCoeff() >= min_eigenvalue)) return Mat::Identity();
  return moment.inverse();
}

/// The moment M_i = (d / pnd0) Σ_j w_ij r_ij ⊗ r_ij / |r_ij|² over all neighbours within re.
template <int Dim>
Eigen::Matrix<double, Dim, Dim> gradientMoment(const Particles<Dim>& p, const NeighborList<Dim>& nl,
                                               std::size_t i, double re, double pnd0) {
  Eigen::Matrix<double, Dim, Dim> m = Eigen::Matrix<double, Dim, Dim>::Zero();
  const NeighborRows rows = nl.within(re);
  for (const auto* j = rows.begin(i); j != rows.end(i); ++j) {
    const Vec<Dim> r = p.position[*j] - p.position[i];
    const double r2 = r.squaredNorm();
    const double w = weightFromSquared(r2, re);
    if (w > 0.0) m += (w / r2) * r * r.transpose();
  }
  return Dim / pnd0 * m;
}

/// The corrected gradient C_i ⟨∇φ⟩_i (φ_ij = φ_j − φ_i): exact for a linear field wherever the
/// correction applies, on any particle arrangement. The tests' form of the solver's
/// pressure_gradient = "corrected".
template <int Dim>
Vec<Dim> correctedGradientAt(const Particles<Dim>& p, const NeighborList<Dim>& nl,
                             const std::vector<double>& phi, std::size_t i, double re, double pnd0,
                             double min_eigenvalue) {
  return gradientCorrection<Dim>(gradientMoment(p, nl, i, re, pnd0), min_eigenvalue) *
         gradientAt(p, nl, phi, i, re, pnd0);
}

/// ⟨∇²φ⟩_i for a scalar field (paper Eq. 3).
template <int Dim>
double laplacianAt(const Particles<Dim>& p, const NeighborList<Dim>& nl,
                   const std::vector<double>& phi, std::size_t i, double re, double lambda0,
                   double pnd0) {
  double s = 0.0;
  const NeighborRows rows = nl.within(re);
  for (const auto* j = rows.begin(i); j != rows.end(i); ++j)
    s += weightFromSquared((p.position[*j] - p.position[i]).squaredNorm(), re) * (phi[*j] - phi[i]);
  return 2.0 * Dim / (lambda0 * pnd0) * s;
}

}  // namespace greenmps
