// Diagnoses for a run that goes wrong: which particle, where, and the local state that
// explains it (pressure, compression, nearest neighbour). Used by run.cpp's guards; no I/O.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "mps/particles.hpp"

namespace greenmps {

/// Index of the fastest fluid particle (largest |u|; largest velocity component when |u|²
/// overflows), or p.size() when there is none.
template <int Dim>
std::size_t fastestFluid(const Particles<Dim>& p);

/// One line on particle i: "particle id N at (x, y) m, |u| = U m/s, p = P Pa,
/// pnd/pnd0 = R, nearest: id M (fluid|wall|dummy) at D l0". The nearest particle is found by
/// a scan over all particles (O(N), for the rare diagnosis only). pnd0 <= 0 omits the ratio.
template <int Dim>
std::string describeParticle(const Particles<Dim>& p, std::size_t i, double l0, double pnd0);

/// The first non-finite fluid particle (position, velocity or pressure), with its position at
/// the start of the step when that is known (start, indexed by particle id: the step may
/// reorder the particles); when every component is
/// finite but |u|² overflows, the fastest particle. Counts the non-finite ones.
template <int Dim>
std::string describeNonFinite(const Particles<Dim>& p, const std::vector<Vec<Dim>>& start);

}  // namespace greenmps
