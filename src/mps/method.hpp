// The numerical method's choices and coefficients (SPEC §2), as the solver reads them: plain
// data with an enum per named option, and the options' names for the case layer.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace greenmps {

/// Pressure-gradient variants (SPEC §2): P_j − P_i as printed in the paper ("difference"),
/// P_j − P̂_i with P̂_i the neighbourhood minimum (Koshizuka & Oka 1996, "min"), P_j + P_i ("sum");
/// and beyond the paper the difference and min forms with Khayyer & Gotoh's correction matrix
/// C_i = [(d/pnd0) Σ_j w_ij r_ij ⊗ r_ij / |r_ij|²]⁻¹ applied to the sum ("corrected",
/// "corrected-min"): first-order consistent, the gradient of a linear field exact on any
/// particle set whose matrix is invertible (docs/algorithm.md step 7).
enum class PressureGradient { difference, min, sum, corrected, corrected_min };
enum class SourcePnd { start, predicted };
enum class SourceVelocity { predicted, start };
enum class WallSurface { npcd, pnd };
enum class PpeLaplacian { standard, higher_order };
enum class NegativePressure { keep, clip };
enum class DummyInGradient { mirror, exclude, zero };
enum class Shifting { none, velocity, fixed };
enum class Collision { none, koshizuka };
enum class PpeInitialGuess { extrapolated, previous };
enum class PpePreconditioner { jacobi, two_level, none };
enum class ParticleOrder { cell, input };

/// The case-file names of an option's values, in the enum's order (the order a refusal lists
/// them in).
template <class E>
struct ChoiceNames;
template <>
struct ChoiceNames<PressureGradient> {
  static constexpr std::array<std::string_view, 5> list{"difference", "min", "sum", "corrected",
                                                        "corrected-min"};
};
template <>
struct ChoiceNames<SourcePnd> {
  static constexpr std::array<std::string_view, 2> list{"start", "predicted"};
};
template <>
struct ChoiceNames<SourceVelocity> {
  static constexpr std::array<std::string_view, 2> list{"predicted", "start"};
};
template <>
struct ChoiceNames<WallSurface> {
  static constexpr std::array<std::string_view, 2> list{"npcd", "pnd"};
};
template <>
struct ChoiceNames<PpeLaplacian> {
  static constexpr std::array<std::string_view, 2> list{"standard", "higher-order"};
};
template <>
struct ChoiceNames<NegativePressure> {
  static constexpr std::array<std::string_view, 2> list{"keep", "clip"};
};
template <>
struct ChoiceNames<DummyInGradient> {
  static constexpr std::array<std::string_view, 3> list{"mirror", "exclude", "zero"};
};
template <>
struct ChoiceNames<Shifting> {
  static constexpr std::array<std::string_view, 3> list{"none", "velocity", "fixed"};
};
template <>
struct ChoiceNames<Collision> {
  static constexpr std::array<std::string_view, 2> list{"none", "koshizuka"};
};
template <>
struct ChoiceNames<PpeInitialGuess> {
  static constexpr std::array<std::string_view, 2> list{"extrapolated", "previous"};
};
template <>
struct ChoiceNames<PpePreconditioner> {
  static constexpr std::array<std::string_view, 3> list{"jacobi", "two-level", "none"};
};
template <>
struct ChoiceNames<ParticleOrder> {
  static constexpr std::array<std::string_view, 2> list{"cell", "input"};
};

/// The case-file name of `value` ("two-level" for PpePreconditioner::two_level).
template <class E>
constexpr std::string_view nameOf(E value) {
  return ChoiceNames<E>::list[static_cast<std::size_t>(value)];
}

/// The value named `name`, or none when no value has that name.
template <class E>
constexpr std::optional<E> valueNamed(std::string_view name) {
  for (std::size_t k = 0; k < ChoiceNames<E>::list.size(); ++k)
    if (ChoiceNames<E>::list[k] == name) return static_cast<E>(k);
  return std::nullopt;
}

/// The corrected pressure gradients apply C_i only where the smallest eigenvalue of its inverse
/// (the moment matrix, the identity on a full lattice, 0.5 normal to a flat free surface) is at
/// least this: a splash particle with one or two neighbours in a line has a singular moment,
/// and there the uncorrected sum is used (C_i amplifies by at most 1/0.25 = 4).
inline constexpr double kGradientCorrectionMinEigenvalue = 0.25;

/// The default A of method.shifting = "fixed" (stable for A <= 0.5: src/case/case_loader.cpp).
inline constexpr double kFixedShiftingCoefficient = 0.01;
/// The upper ends of method.compressibility's [m s²/kg] and disturbance_speed's [m/s] ranges:
/// 10⁵ times the paper's α_c (1e-8), and beyond the speed of sound in water.
inline constexpr double kMaxCompressibility = 1e-3;
inline constexpr double kMaxDisturbanceSpeed = 1e4;

/// The numerical method (SPEC §2). Every choice the paper leaves open is a named option, parsed
/// once by the case loader; the solver branches on the enums, never on a name.
struct Method {
  double re_small = 2.1;  // r_e for pnd, gradient, divergence, free surface [l0]
  double re_large = 4.0;  // r_e for the Laplacian (PPE, viscosity) [l0]
  PressureGradient pressure_gradient = PressureGradient::sum;  // docs/algorithm.md step 7
  SourcePnd source_pnd = SourcePnd::start;                     // pnd in the TCPI source
  SourceVelocity source_velocity = SourceVelocity::predicted;  // u in the TCPI source
  double compressibility = 1.0e-8;                             // α_c [m s²/kg]
  double disturbance_speed = 1.0;                              // C_s [m/s]
  double surface_beta = 0.98;                                  // NPCD pnd threshold β
  double surface_delta = 0.2;                                  // NPCD centroid threshold δ [l0]
  // Free-surface test of wall particles: "npcd" (the fluid's test) or "pnd" (pnd < β pnd0
  // alone: a wall particle's missing neighbours can only be missing fluid).
  WallSurface wall_surface = WallSurface::npcd;
  // A particle marked surface at the previous step stays marked while pnd < (β + h) pnd0 and
  // σ > (δ − h) l0; 0 = the paper's test without memory.
  double surface_hysteresis = 0.0;
  // The pnd threshold as a band of half-width ε: a particle that passes the centroid test
  // with pnd in ((β − ε) pnd0, (β + ε) pnd0) keeps an equation whose pressure is drawn to 0
  // as its pnd falls through the band (docs/algorithm.md step 4); 0 = the paper's sharp test.
  double surface_band = 0.0;
  // The PPE's Laplacian: "standard" ((2d/(λ0 pnd0)) Σ P_ij w, paper Eq. 3) or "higher-order"
  // (Khayyer & Gotoh 2010's 1/r³ pair weight, normalised on the full lattice as λ0 normalises
  // w: (2d / Σ_lattice 1/r) Σ P_ij / r³; docs/algorithm.md step 5). Viscosity keeps "standard".
  PpeLaplacian ppe_laplacian = PpeLaplacian::standard;
  // Solved pressures below zero: "keep" (the paper's solve as is) or "clip" (set to 0).
  NegativePressure negative_pressure = NegativePressure::keep;
  // How dummy particles enter the pressure gradient: "mirror" (P of the nearest wall particle
  // of the body, extended hydrostatically), "exclude", or "zero" (P = 0).
  DummyInGradient dummy_in_gradient = DummyInGradient::mirror;
  // Particle shifting after the correction (beyond the paper's method): "none", "velocity"
  // (δr = −A l0 |u| Δt ∇C, Skillen et al. 2013) or "fixed" (δr = −A l0² ∇C, Lind et al.
  // 2012); none within r_e,small of the free surface (docs/algorithm.md).
  Shifting shifting = Shifting::none;
  double shifting_coefficient = 2.0;           // A ("velocity"; "fixed": kFixedShiftingCoefficient)
  Collision collision = Collision::koshizuka;  // docs/algorithm.md step 9
  double collision_distance = 0.85;            // [l0]
  double collision_restitution = 0.2;
  double ppe_tolerance = 1.0e-8;  // relative residual ‖r‖/‖b‖
  // CG's initial guess: "extrapolated" 2Pⁿ − Pⁿ⁻¹ where both were solved, else Pⁿ;
  // "previous" Pⁿ. Changes the iteration count, not the tolerance (docs/algorithm.md step 6).
  PpeInitialGuess ppe_initial_guess = PpeInitialGuess::extrapolated;
  int ppe_max_iterations = 2000;
  int ppe_max_failures = 20;  // stop after this many consecutive unconverged PPEs; 0 = never
  PpePreconditioner ppe_preconditioner = PpePreconditioner::two_level;
  double ppe_coarse_size = 4.0;  // two-level: side of the aggregation cells [l0]
  int ppe_coarse_reuse = 4;      // two-level: steps one coarse operator (A_c and factor) serves
  double neighbor_skin = 0.3;    // Verlet skin [l0]
  // Particle order in memory: "cell" (sorted by the neighbour grid's cell at every list
  // rebuild) or "input" (the builder's order, kept). Changes only the rounding of sums.
  ParticleOrder particle_order = ParticleOrder::cell;
};

}  // namespace greenmps
