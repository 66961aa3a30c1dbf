// The MPS projection step with the TCPI source (paper §2.2, Eq. 6; SPEC §2).
#include "mps/solver.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "mps/operators.hpp"
#include "mps/parallel.hpp"

namespace greenmps {

namespace {
class PhaseTimer {
 public:
  explicit PhaseTimer(double& slot) : slot_(slot), t0_(omp_get_wtime()) {}
  ~PhaseTimer() { slot_ += omp_get_wtime() - t0_; }
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;

 private:
  double& slot_;
  double t0_;
};

}  // namespace

template <int Dim>
MpsSolver<Dim>::MpsSolver(const SolverSetup& setup)
    : method_(setup.method),
      l0_(setup.spacing),
      rho_(setup.density),
      nu_(setup.viscosity),
      gravity_(Vec<Dim>::Zero()),
      re_small_(setup.method.re_small * setup.spacing),
      re_large_(setup.method.re_large * setup.spacing),
      small_(setup.small),
      large_(setup.large),
      higher_order_laplacian_(setup.method.ppe_laplacian == PpeLaplacian::higher_order
                                  ? 2.0 * Dim / large_.inverse_sum
                                  : 0.0),
      source_pnd_start_(setup.method.source_pnd == SourcePnd::start),
      source_velocity_start_(setup.method.source_velocity == SourceVelocity::start),
      sort_by_cell_(setup.method.particle_order == ParticleOrder::cell),
      extrapolate_guess_(setup.method.ppe_initial_guess == PpeInitialGuess::extrapolated),
      wall_surface_by_pnd_(setup.method.wall_surface == WallSurface::pnd),
      clip_negative_pressure_(setup.method.negative_pressure == NegativePressure::clip),
      gravity_ramp_(setup.gravity_ramp),
      ramp_origin_(setup.ramp_origin),
      nl_(std::max(re_small_, re_large_), setup.method.neighbor_skin * setup.spacing,
          std::min(re_small_, re_large_)),
      two_level_(setup.method.ppe_coarse_size * setup.spacing, setup.method.ppe_coarse_reuse) {
  for (int d = 0; d < Dim; ++d) gravity_[d] = setup.gravity[static_cast<std::size_t>(d)];
  // The band's stiffness is the diagonal a full lattice of Dirichlet neighbours would add
  // (c Σ w = 2d/λ0; K Σ 1/r³ for the higher-order Laplacian): at s = 1/2 the penalty weighs
  // as much as the Laplacian.
  band_stiffness_ = higher_order_laplacian_ > 0.0
                        ? higher_order_laplacian_ * large_.inverse_cube_sum
                        : 2.0 * Dim / large_.lambda0;
  // The PPE's coefficients but the compressibility term ρ α_c / Δt², which is the step's.
  ppe_coefficients_.re_large = re_large_;
  ppe_coefficients_.lambda0 = large_.lambda0;
  ppe_coefficients_.pnd0_large = large_.pnd0;
  ppe_coefficients_.higher_order = higher_order_laplacian_;
}

template <int Dim>
void MpsSolver<Dim>::initialize(Particles<Dim>& p, double time) {
  time_ = time;
  if (sort_by_cell_) sortByCell(p);
  findMirrors(p);
  if (sort_by_cell_)
    nl_.buildFromCellOrder(p);
  else
    nl_.build(p);
  finishInitialize(p);
}

template <int Dim>
void MpsSolver<Dim>::restore(Particles<Dim>& p, double time,
                             const std::vector<Vec<Dim>>& list_origin,
                             const CoarseOperatorState* coarse) {
  if (list_origin.size() != p.size())
    throw std::invalid_argument("MpsSolver::restore: " + std::to_string(list_origin.size()) +
                                " list positions for " + std::to_string(p.size()) + " particles");
  if (coarse != nullptr) two_level_.restore(*coarse);
  time_ = time;
  findMirrors(p);
  nl_.build(p, list_origin);
  finishInitialize(p);
}

template <int Dim>
CoarseOperatorState MpsSolver<Dim>::coarseState() const {
  return two_level_.state();
}

template <int Dim>
void MpsSolver<Dim>::finishInitialize(Particles<Dim>& p) {
  computePnd(p, nl_, re_small_, p.pnd);
  detectFreeSurface(p, nl_, p.pnd, re_small_, small_.pnd0, method_.surface_beta,
                    method_.surface_delta * l0_, wall_surface_by_pnd_);
}

template <int Dim>
StepInfo MpsSolver<Dim>::step(Particles<Dim>& p, double dt) {
  StepInfo info;
  info.dt = dt;
  keepStartOfStep(p, info);   // 0. start-of-step state
  predict(p, dt);             // 1. explicit step: u*, r*
  searchNeighbours(p, info);  // 2. neighbour search at r*
  computePndStar(p);          // 3. pnd* (and the source's divergence)
  detectSurface(p, info);     // 4. free surface, NPCD
  assemblePpe(p, dt, info);   // 5. PPE with the TCPI source
  solvePressure(p, info);     // 6. solve
  pressureGradient(p);        // 7. pressure gradient
  correct(p, dt);             // 8. correction of u and r
  collide(p, dt);             // 9. collision (method.collision)
  shift(p, dt, info);         // 10. particle shifting (method.shifting)
  measure(p, info);
  time_ += dt;
  return info;
}

template <int Dim>
void MpsSolver<Dim>::keepStartOfStep(Particles<Dim>& p, StepInfo& info) {
  {
    PhaseTimer t(times_.neighbours);
    info.neighbours_rebuilt = refreshNeighbours(p);
  }
  if (source_pnd_start_) {
    PhaseTimer t(times_.pnd_surface);
    computePnd(p, nl_, re_small_, pnd_start_);
  }
  if (source_velocity_start_) u_start_ = p.velocity;
}

template <int Dim>
void MpsSolver<Dim>::searchNeighbours(Particles<Dim>& p, StepInfo& info) {
  PhaseTimer t(times_.neighbours);
  info.neighbours_rebuilt = refreshNeighbours(p) || info.neighbours_rebuilt;
}

template <int Dim>
void MpsSolver<Dim>::computePndStar(Particles<Dim>& p) {
  PhaseTimer t(times_.pnd_surface);
  // The divergence waits for buildRhs in the scratch (free from the predictor's end to the
  // pressure gradient; the sort at step 2 used it before).
  work_vec_.resize(p.size());
  computePndAndDivergence(p, nl_, re_small_, small_.pnd0,
                          source_velocity_start_ ? u_start_ : p.velocity, p.pnd,
                          [this](std::size_t i, double div) { work_vec_[i][0] = div; });
}

template <int Dim>
void MpsSolver<Dim>::detectSurface(Particles<Dim>& p, StepInfo& info) {
  PhaseTimer t(times_.pnd_surface);
  const double band = method_.surface_band;
  info.surface = detectFreeSurface(p, nl_, p.pnd, re_small_, small_.pnd0,
                                   method_.surface_beta + band, method_.surface_delta * l0_,
                                   wall_surface_by_pnd_, method_.surface_hysteresis, l0_);
  if (band > 0.0)
    info.surface = relaxSurfaceBand(p, p.pnd, small_.pnd0, method_.surface_beta, band,
                                    band_stiffness_, band_penalty_);
}

template <int Dim>
void MpsSolver<Dim>::assemblePpe(const Particles<Dim>& p, double dt, StepInfo& info) {
  PhaseTimer t(times_.assembly);
  info.unknowns = numberUnknowns(p, unknown_of_, particle_of_);
  PpeCoefficients coef = ppe_coefficients_;
  coef.compressibility = rho_ * method_.compressibility / (dt * dt);
  if (method_.surface_band > 0.0) coef.penalty = &band_penalty_;
  assemblePpeMatrix(p, nl_, unknown_of_, particle_of_, coef, matrix_);
  buildRhs(p);
  if (method_.ppe_preconditioner == PpePreconditioner::two_level)
    two_level_.update(p, particle_of_, matrix_);
}

template <int Dim>
void MpsSolver<Dim>::solvePressure(Particles<Dim>& p, StepInfo& info) {
  PhaseTimer t(times_.solve);
  const std::size_t n = p.size();
  x_.resize(info.unknowns);
  parallelFor(info.unknowns, [&](std::size_t k) {
    // A zero is a Dirichlet surface value (or a fresh particle): no trend to follow there.
    const auto i = static_cast<std::size_t>(particle_of_[k]);
    const double now = p.pressure[i];
    const double before = p.pressure_previous[i];
    x_[k] = extrapolate_guess_ && now != 0.0 && before != 0.0 ? 2.0 * now - before : now;
  });
  const CgResult cg = solveCg(
      matrix_, rhs_, x_, method_.ppe_tolerance, method_.ppe_max_iterations,
      method_.ppe_preconditioner, cg_,
      method_.ppe_preconditioner == PpePreconditioner::two_level ? &two_level_.coarse() : nullptr);
  info.ppe_iterations = cg.iterations;
  info.ppe_residual = cg.residual;
  info.ppe_converged = cg.converged;
  parallelFor(n, [&](std::size_t i) {
    const double value = unknown_of_[i] >= 0 ? x_[unknown_of_[i]] : 0.0;
    p.pressure_previous[i] = static_cast<float>(p.pressure[i]);
    p.pressure[i] = clip_negative_pressure_ ? std::max(value, 0.0) : value;
  });
  setDummyPressure(p);
}

template <int Dim>
void MpsSolver<Dim>::measure(const Particles<Dim>& p, StepInfo& info) const {
  const std::size_t n = p.size();
  info.max_speed = std::sqrt(parallelMax(n, 0.0, [&](std::size_t i) {
    return p.kind[i] == Kind::fluid ? p.velocity[i].squaredNorm() : 0.0;
  }));
  info.courant = info.max_speed * info.dt / l0_;
  const double bad = parallelMax(n, 0.0, [&](std::size_t i) {
    if (p.kind[i] != Kind::fluid) return 0.0;
    return (p.position[i].allFinite() && p.velocity[i].allFinite() && std::isfinite(p.pressure[i]))
               ? 0.0
               : 1.0;
  });
  info.finite = bad == 0.0 && std::isfinite(info.max_speed);
}

template <int Dim>
void MpsSolver<Dim>::predict(Particles<Dim>& p, double dt) {
  PhaseTimer t(times_.predictor);
  // Optional smooth start of gravity, evaluated mid-step: g (1 − cos(π t/T)) / 2, with t from
  // the start of the simulation (of settling, when there is any).
  const double t_mid = time_ - ramp_origin_ + 0.5 * dt;
  const double ramp = (gravity_ramp_ > 0.0 && t_mid < gravity_ramp_)
                          ? 0.5 * (1.0 - std::cos(M_PI * t_mid / gravity_ramp_))
                          : 1.0;
  const Vec<Dim> g = ramp * gravity_;
  if (nu_ > 0.0) {
    laplacianVector(p, nl_, p.velocity, re_large_, large_.lambda0, large_.pnd0, work_vec_);
  } else {
    work_vec_.assign(p.size(), Vec<Dim>::Zero());
  }
  parallelFor(p.size(), [&](std::size_t i) {
    if (p.kind[i] != Kind::fluid) return;
    p.velocity[i] += dt * (nu_ * work_vec_[i] + g);
    p.position[i] += dt * p.velocity[i];
  });
}

template <int Dim>
void MpsSolver<Dim>::buildRhs(const Particles<Dim>& p) {
  // b_i = −[ C_s² ρ/l0² (pnd0 − pnd_i)/pnd0 + C_s ρ/l0 ⟨∇·u⟩_i ]  (sign: A = −(∇² − κ)).
  const double cs = method_.disturbance_speed;
  const double pnd0 = small_.pnd0;
  const double c_pnd = cs * cs * rho_ / (l0_ * l0_);
  const double c_div = cs * rho_ / l0_;
  const std::vector<double>& pnd = source_pnd_start_ ? pnd_start_ : p.pnd;
  rhs_.resize(particle_of_.size());
  parallelFor(particle_of_.size(), [&](std::size_t k) {
    const std::size_t i = static_cast<std::size_t>(particle_of_[k]);
    const double div = work_vec_[i][0];  // ⟨∇·u⟩_i, computed with pnd* at step 3
    rhs_[k] = -(c_pnd * (pnd0 - pnd[i]) / pnd0 + c_div * div);
  });
}

template <int Dim>
void MpsSolver<Dim>::pressureGradient(const Particles<Dim>& p) {
  PhaseTimer t(times_.correction);
  // ⟨∇P⟩_i = (d / pnd0) Σ_j (P_j ∘ P_i) r_ij w_ij / |r_ij|²   (paper Eq. 3, SPEC §2 variants);
  // the corrected forms multiply it by C_i = M_i⁻¹, M_i = (d / pnd0) Σ_j w_ij r_ij ⊗ r_ij / |r_ij|²
  // over the same neighbours (gradientCorrection, src/mps/operators.hpp).
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  const double c = Dim / small_.pnd0;
  const double re = re_small_;
  const PressureGradient form = method_.pressure_gradient;
  const bool corrected =
      form == PressureGradient::corrected || form == PressureGradient::corrected_min;
  const bool use_min = form == PressureGradient::min || form == PressureGradient::corrected_min;
  auto& grad_p = work_vec_;  // scratch: the predictor is done with it, correct() consumes it
  grad_p.resize(p.size());
  const NeighborRows rows = nl_.within(re);
  parallelFor(p.size(), [&](std::size_t i) {
    Vec<Dim> g = Vec<Dim>::Zero();
    Mat m = Mat::Zero();
    if (p.kind[i] == Kind::fluid) {
      auto counts = [&](std::int32_t j) {
        return p.kind[j] != Kind::dummy || method_.dummy_in_gradient != DummyInGradient::exclude;
      };
      double p_ref = p.pressure[i];
      if (use_min) {
        for (const auto* j = rows.begin(i); j != rows.end(i); ++j)
          if (counts(*j) && (p.position[*j] - p.position[i]).squaredNorm() < re * re)
            p_ref = std::min(p_ref, p.pressure[*j]);
      }
      for (const auto* j = rows.begin(i); j != rows.end(i); ++j) {
        if (!counts(*j)) continue;
        const Vec<Dim> r = p.position[*j] - p.position[i];
        const double r2 = r.squaredNorm();
        const double w = weightFromSquared(r2, re);
        if (w <= 0.0) continue;
        const double pj = p.pressure[*j];  // dummy: 0, or mirrored (setDummyPressure)
        double dp = 0.0;
        switch (form) {
          case PressureGradient::difference:
          case PressureGradient::corrected:
            dp = pj - p.pressure[i];
            break;
          case PressureGradient::min:
          case PressureGradient::corrected_min:
            dp = pj - p_ref;
            break;
          case PressureGradient::sum:
            dp = pj + p.pressure[i];
            break;
        }
        g += dp * w / r2 * r;
        if (corrected) m += (w / r2) * r * r.transpose();
      }
      if (corrected) g = gradientCorrection<Dim>(c * m, kGradientCorrectionMinEigenvalue) * g;
    }
    grad_p[i] = c * g;
  });
}

template <int Dim>
bool MpsSolver<Dim>::refreshNeighbours(Particles<Dim>& p) {
  if (!nl_.stale(p)) return false;
  if (sort_by_cell_) {
    sortByCell(p);
    nl_.buildFromCellOrder(p);
  } else {
    nl_.build(p);
  }
  return true;
}

template <int Dim>
void MpsSolver<Dim>::sortByCell(Particles<Dim>& p) {
  // Every array indexed by particle follows the permutation: the particle fields, the
  // start-of-step state kept for the source (a rebuild after the predictor falls between its
  // computation and its use) and the dummies' mirror table, whose values are indices too.
  // The lists are rebuilt right after, so nothing else refers to the old order.
  if (!nl_.cellOrder(p, order_)) return;  // already in cell order
  const std::size_t n = p.size();
  work_vec_.resize(n);  // scratch: free between the predictor and the collision
  auto permute = [&](auto& field) {
    using T = typename std::decay_t<decltype(field)>::value_type;
    if (field.size() != n) return;
    if constexpr (std::is_same_v<T, Vec<Dim>>) {
      parallelFor(n, [&](std::size_t k) { work_vec_[k] = field[order_[k]]; });
      field.swap(work_vec_);
    } else {
      // Scalars go through the same buffer as bytes (memcpy: defined for these types).
      static_assert(std::is_trivially_copyable_v<T> && sizeof(T) <= sizeof(Vec<Dim>));
      auto* bytes = reinterpret_cast<unsigned char*>(work_vec_.data());
      parallelFor(n, [&](std::size_t k) {
        std::memcpy(bytes + k * sizeof(T), &field[order_[k]], sizeof(T));
      });
      std::memcpy(static_cast<void*>(field.data()), bytes, n * sizeof(T));
    }
  };
  p.forEachField([&](const char*, auto& field) { permute(field); });
  permute(pnd_start_);
  permute(u_start_);
  permute(mirror_of_);
  // The mirrors' values are old indices: they need the inverse permutation, which replaces
  // order_ in place (each cycle followed once, a visited entry held as its complement), so
  // no second index array is kept per particle.
  auto& place = order_;
  for (std::size_t i = 0; i < n; ++i) {
    if (place[i] < 0) continue;  // its cycle is done
    const auto start = static_cast<std::int32_t>(i);
    std::int32_t prev = start;
    std::int32_t cur = place[i];
    while (cur != start) {
      const std::int32_t next = place[static_cast<std::size_t>(cur)];
      place[static_cast<std::size_t>(cur)] = ~prev;
      prev = cur;
      cur = next;
    }
    place[i] = ~prev;
  }
  for (auto& k : place) k = ~k;
  for (auto& m : mirror_of_) m = m >= 0 ? place[static_cast<std::size_t>(m)] : -1;
}

template <int Dim>
void MpsSolver<Dim>::findMirrors(const Particles<Dim>& p) {
  // Nearest wall particle of the same body for every dummy particle (bodies are fixed, so
  // once). A dummy with no wall particle within r_e,small keeps P = 0.
  mirror_of_.assign(p.size(), -1);
  if (method_.dummy_in_gradient != DummyInGradient::mirror) return;
  // Search from each wall particle to the dummies around it (dummies get no list rows).
  Particles<Dim> fixed;
  std::vector<std::int32_t> index_of;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.kind[i] != Kind::fluid) {
      fixed.add(p.position[i], p.kind[i], p.body[i]);
      index_of.push_back(static_cast<std::int32_t>(i));
    }
  NeighborList<Dim> nl(re_small_, 0.0);
  nl.build(fixed);
  std::vector<double> best(p.size(), std::numeric_limits<double>::max());
  for (std::size_t a = 0; a < fixed.size(); ++a) {
    if (fixed.kind[a] != Kind::wall) continue;
    for (const auto* b = nl.begin(a); b != nl.end(a); ++b) {
      if (fixed.kind[*b] != Kind::dummy || fixed.body[*b] != fixed.body[a]) continue;
      const std::size_t d = static_cast<std::size_t>(index_of[*b]);
      const double r2 = (fixed.position[*b] - fixed.position[a]).squaredNorm();
      if (r2 < best[d]) {  // ties go to the first wall particle: deterministic
        best[d] = r2;
        mirror_of_[d] = index_of[a];
      }
    }
  }
}

template <int Dim>
void MpsSolver<Dim>::setDummyPressure(Particles<Dim>& p) const {
  // "mirror": P_d = P_w + ρ g·(r_d − r_w) from the nearest wall particle w when it is wet
  // (P_w > 0), so the pressure field continues into the wall and a fluid particle next to
  // it sees a complete neighbourhood in the gradient. Otherwise dummies stay at P = 0.
  if (method_.dummy_in_gradient != DummyInGradient::mirror) return;
  parallelFor(p.size(), [&](std::size_t i) {
    const std::int32_t w = mirror_of_[i];
    if (p.kind[i] != Kind::dummy || w < 0) return;
    const double pw = p.pressure[w];
    p.pressure[i] = pw > 0.0 ? pw + rho_ * gravity_.dot(p.position[i] - p.position[w]) : 0.0;
  });
}

template <int Dim>
void MpsSolver<Dim>::correct(Particles<Dim>& p, double dt) {
  PhaseTimer t(times_.correction);
  // u^{n+1} = u* − Δt/ρ ∇P,  r^{n+1} = r* + Δt (u^{n+1} − u*).
  parallelFor(p.size(), [&](std::size_t i) {
    if (p.kind[i] != Kind::fluid) return;
    const Vec<Dim> du = -dt / rho_ * work_vec_[i];  // ⟨∇P⟩_i from pressureGradient()
    p.velocity[i] += du;
    p.position[i] += dt * du;
  });
}

template <int Dim>
void MpsSolver<Dim>::collide(Particles<Dim>& p, double dt) {
  if (method_.collision != Collision::koshizuka) return;
  PhaseTimer t(times_.correction);
  // Pairwise inelastic collision for particles closer than collision_distance l0 and
  // approaching (Koshizuka & Oka 1996; restitution e). Fixed particles have infinite mass.
  // Velocities are read from the corrected field and written to a copy: order-independent.
  const double dc = method_.collision_distance * l0_;
  const double e = method_.collision_restitution;
  work_vec_ = p.velocity;
  const NeighborRows rows = nl_.within(dc);
  parallelFor(p.size(), [&](std::size_t i) {
    if (p.kind[i] != Kind::fluid) return;
    Vec<Dim> u = p.velocity[i];
    for (const auto* j = rows.begin(i); j != rows.end(i); ++j) {
      const Vec<Dim> r = p.position[*j] - p.position[i];
      const double r2 = r.squaredNorm();
      if (r2 >= dc * dc || r2 == 0.0) continue;
      const double approach = (p.velocity[i] - p.velocity[*j]).dot(r) / r2;
      if (approach <= 0.0) continue;
      const double share = p.kind[*j] == Kind::fluid ? 0.5 : 1.0;
      u -= (1.0 + e) * share * approach * r;
    }
    work_vec_[i] = u;
  });
  parallelFor(p.size(), [&](std::size_t i) {
    if (p.kind[i] != Kind::fluid) return;
    p.position[i] += dt * (work_vec_[i] - p.velocity[i]);
    p.velocity[i] = work_vec_[i];
  });
}

template <int Dim>
void MpsSolver<Dim>::shift(Particles<Dim>& p, double dt, StepInfo& info) {
  if (method_.shifting == Shifting::none) return;
  {
    // The correction and the collision moved the particles since the lists were checked.
    PhaseTimer t(times_.neighbours);
    info.neighbours_rebuilt = refreshNeighbours(p) || info.neighbours_rebuilt;
  }
  PhaseTimer t(times_.correction);
  // Fickian particle shifting: δr_i = −D ⟨∇C⟩_i (concentrationGradientAt), with
  // D = A l0 |u_i| Δt ("velocity", Skillen et al. 2013) or A l0² ("fixed", Lind et al. 2012).
  // Particles near the free surface (a surface particle, or one with a surface fluid
  // neighbour within r_e,small) are not shifted: there ∇C is dominated by the missing
  // neighbours above the surface, which are not a density deficit to fill, and a shift down
  // it would diffuse the surface outwards (DualSPHysics likewise shifts only below its
  // free-surface threshold). A shift is capped at 0.2 l0. Velocities are left as they are
  // (no Taylor correction).
  const double re = re_small_;
  const double a = method_.shifting_coefficient;
  const double cap = 0.2 * l0_;
  auto& dr = work_vec_;  // scratch: the correction and the collision are done with it
  dr.resize(p.size());
  const NeighborRows rows = nl_.within(re);
  parallelFor(p.size(), [&](std::size_t i) {
    dr[i] = Vec<Dim>::Zero();
    if (p.kind[i] != Kind::fluid || p.surface[i] != 0) return;
    for (const auto* j = rows.begin(i); j != rows.end(i); ++j)
      if (p.surface[*j] != 0 && p.kind[*j] == Kind::fluid &&
          (p.position[*j] - p.position[i]).squaredNorm() < re * re)
        return;
    const double d = method_.shifting == Shifting::velocity ? a * l0_ * p.velocity[i].norm() * dt
                                                            : a * l0_ * l0_;
    Vec<Dim> s = -d * concentrationGradientAt(p, nl_, i, re, small_.pnd0);
    const double len = s.norm();
    if (len > cap) s *= cap / len;
    dr[i] = s;
  });
  parallelFor(p.size(), [&](std::size_t i) { p.position[i] += dr[i]; });
}

template class MpsSolver<2>;
template class MpsSolver<3>;

}  // namespace greenmps
