// One MPS time step (SPEC §2, paper §2.2) on a particle set. No I/O: the run loop outside
// owns the schedule, probes, snapshots and progress.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "mps/coarse_state.hpp"
#include "mps/kernel.hpp"
#include "mps/method.hpp"
#include "mps/neighbors.hpp"
#include "mps/particles.hpp"
#include "mps/ppe.hpp"
#include "mps/two_level.hpp"

namespace greenmps {

/// What the solver needs of a case, and nothing of its format: the method, the fluid's
/// constants, when gravity's ramp begins, and pnd0 and λ0 of the lattice the fluid starts on
/// (the case layer computes them: solverSetup in case/geometry.hpp).
struct SolverSetup {
  Method method;
  double spacing = 0.0;                            // l0 [m]
  double density = 1001.0;                         // ρ [kg/m³]
  double viscosity = 1e-6;                         // ν [m²/s]
  std::array<double, 3> gravity{0.0, -9.81, 0.0};  // g [m/s²]; the first Dim components act
  double gravity_ramp = 0.0;  // [s]: g grows as (1 − cos(π t/T))/2 over T; 0 = at once
  double ramp_origin = 0.0;   // [s]: when the ramp begins (−the settling time; 0 without one)
  LatticeConstants small;     // at r_e,small = method.re_small l0
  LatticeConstants large;     // at r_e,large = method.re_large l0
};

/// What one step did, for the log and the run guards.
struct StepInfo {
  double dt = 0.0;
  int ppe_iterations = 0;
  double ppe_residual = 0.0;
  bool ppe_converged = true;
  std::size_t unknowns = 0;
  std::size_t surface = 0;  // free-surface fluid particles
  double max_speed = 0.0;   // fluid, after the correction [m/s]
  double courant = 0.0;     // max_speed Δt / l0
  bool neighbours_rebuilt = false;
  bool finite = true;  // every fluid position, velocity and pressure finite
};

/// Wall-clock seconds spent in each phase of the step, accumulated over steps.
struct PhaseTimes {
  double neighbours = 0.0, predictor = 0.0, pnd_surface = 0.0, assembly = 0.0, solve = 0.0,
         correction = 0.0;
};

template <int Dim>
class MpsSolver {
 public:
  explicit MpsSolver(const SolverSetup& setup);

  /// Sorts the particles by cell (method.particle_order = "cell"), builds neighbour lists,
  /// pnd and the free-surface flags for the initial state.
  void initialize(Particles<Dim>& p, double time = 0.0);
  /// As initialize() without reordering, with the lists built at `list_origin` (the
  /// neighbours().origin() of an earlier solver on these particles, e.g. from a checkpoint):
  /// the lists, the rebuild schedule and so the particle order are then exactly the earlier
  /// run's. Pass p.position to rebuild at the current positions (after a removal).
  /// With `coarse` (coarseState() of that earlier solver) the two-level preconditioner goes on
  /// with the same kept coarse operator; without it, this solver's own is kept.
  void restore(Particles<Dim>& p, double time, const std::vector<Vec<Dim>>& list_origin,
               const CoarseOperatorState* coarse = nullptr);
  /// The kept coarse operator of the two-level preconditioner (age 0 when none).
  CoarseOperatorState coarseState() const;
  double time() const { return time_; }
  /// Sets the clock without touching the particles: the end of settling is t = 0 exactly.
  void setTime(double time) { time_ = time; }

  /// Advances p by dt, following the numbered algorithm of docs/algorithm.md.
  StepInfo step(Particles<Dim>& p, double dt);

  double spacing() const { return l0_; }
  const LatticeConstants& small() const { return small_; }
  const LatticeConstants& large() const { return large_; }
  const PhaseTimes& phaseTimes() const { return times_; }
  const NeighborList<Dim>& neighbours() const { return nl_; }
  /// The PPE of the last step, for tests and diagnostics.
  const CsrMatrix& lastMatrix() const { return matrix_; }
  const std::vector<double>& lastRhs() const { return rhs_; }

 private:
  // The steps of docs/algorithm.md, each timed into its phase of PhaseTimes.
  /// Step 0: the lists checked, pnd and u at the start kept where the source reads them.
  void keepStartOfStep(Particles<Dim>& p, StepInfo& info);
  void predict(Particles<Dim>& p, double dt);
  void searchNeighbours(Particles<Dim>& p, StepInfo& info);
  /// Step 3: pnd* and ⟨∇·u⟩, the divergence kept in the scratch for buildRhs.
  void computePndStar(Particles<Dim>& p);
  void detectSurface(Particles<Dim>& p, StepInfo& info);
  /// Step 5: the unknowns numbered, the matrix and the right-hand side, the coarse operator.
  void assemblePpe(const Particles<Dim>& p, double dt, StepInfo& info);
  void buildRhs(const Particles<Dim>& p);
  /// Step 6: the PPE solved by PCG from the extrapolated guess; pressures written back (P = 0
  /// off the unknowns, clipped when asked), the previous ones kept, the dummies' set.
  void solvePressure(Particles<Dim>& p, StepInfo& info);
  /// The step's largest fluid speed, Courant number and whether every fluid value is finite.
  void measure(const Particles<Dim>& p, StepInfo& info) const;
  void pressureGradient(const Particles<Dim>& p);
  void correct(Particles<Dim>& p, double dt);
  void collide(Particles<Dim>& p, double dt);
  void shift(Particles<Dim>& p, double dt, StepInfo& info);
  void findMirrors(const Particles<Dim>& p);
  bool refreshNeighbours(Particles<Dim>& p);
  void sortByCell(Particles<Dim>& p);
  void finishInitialize(Particles<Dim>& p);
  void setDummyPressure(Particles<Dim>& p) const;

  Method method_;
  double l0_;
  double rho_;
  double nu_;
  Vec<Dim> gravity_;
  double re_small_, re_large_;
  LatticeConstants small_, large_;
  // method.ppe_laplacian = "higher-order": K = 2d / Σ_lattice 1/r [m] of the pair entry K/r³;
  // 0: the standard Laplacian.
  double higher_order_laplacian_ = 0.0;
  bool source_pnd_start_;
  bool source_velocity_start_;
  std::vector<std::int32_t> mirror_of_;  // dummy → nearest wall particle of its body
  bool sort_by_cell_;                    // method.particle_order = "cell"
  // Scratch of sortByCell (members so that a rebuild allocates nothing once sized):
  // order_[k] is the particle moved to place k; after the move, its inverse (sortByCell).
  std::vector<std::int32_t> order_;
  bool extrapolate_guess_;
  bool wall_surface_by_pnd_;     // method.wall_surface = "pnd"
  bool clip_negative_pressure_;  // method.negative_pressure = "clip"
  double time_ = 0.0;            // simulated time at the start of the next step
  double gravity_ramp_ = 0.0;
  double ramp_origin_ = 0.0;  // when gravity's ramp starts: −settle time, else 0 [s]

  NeighborList<Dim> nl_;
  std::vector<double> pnd_start_;
  std::vector<Vec<Dim>> u_start_;
  // Scratch of one phase at a time: the predictor's viscous term, the sort's permutation
  // buffer, the pressure gradient (pressureGradient() to correct()), the collision's velocities.
  std::vector<Vec<Dim>> work_vec_;
  std::vector<std::int32_t> unknown_of_, particle_of_;
  std::vector<double> band_penalty_;  // method.surface_band's diagonal term per particle
  double band_stiffness_ = 0.0;       // its scale: a full lattice's Dirichlet diagonal
  PpeCoefficients ppe_coefficients_;  // all but the step's compressibility and penalty
  CsrMatrix matrix_;
  std::vector<double> rhs_, x_;
  CgWorkspace cg_;
  TwoLevelPreconditioner<Dim> two_level_;
  PhaseTimes times_;
};

}  // namespace greenmps
