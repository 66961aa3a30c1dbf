// Builds the initial particles of a case on a square lattice of spacing l0 (2D).
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include "case/case_config.hpp"
#include "case/packing.hpp"
#include "mps/kernel.hpp"
#include "mps/particles.hpp"
#include "mps/solver.hpp"

namespace greenmps {

/// Impossible geometry found while building particles (e.g. an empty fluid region).
class GeometryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Lattice nodes sit at ((i + ½) l0, (j + ½) l0), so boundaries on multiples of l0 fall
/// midway between nodes. A node inside a body's shape is solid; its layer is its
/// Chebyshev (8-neighbour) lattice distance to the nearest non-solid node: layer 1 is
/// "wall", layers 2..wall_layers are "dummy", deeper nodes are dropped (hollow bodies).
/// Thin bodies wetted on both sides thus get wall particles on both faces. A node not
/// solid and inside a fluid region becomes a fluid particle. Each wall particle gets the
/// area vector of the lattice faces it exposes to non-solid nodes (4-neighbours), which
/// the force probes integrate. With particles.packing = "hexagonal" the fluid boxes are
/// filled with fitHexagonalRows (packing.hpp) instead of the lattice's nodes. With
/// particles.jitter > 0 the fluid particles are then displaced (jitterFluid).
/// Explicitly instantiated for 2: the case format's shapes are 2D (3D is issue 44).
template <int Dim>
Particles<Dim> buildParticles(const CaseConfig& config);

/// The lattice a case's fluid is generated on, whose sums give pnd0 and λ0: the square
/// lattice of l0, or with particles.packing = "hexagonal" the rows fitted to its first fluid
/// box (the loader refuses boxes whose rows differ: case_checks.cpp).
RowLattice fluidLattice(const CaseConfig& config);

/// The constants (pnd0, λ0, …) at radius `re` [m] of fluidLattice: latticeConstants<2> for
/// the square packing, rowLatticeConstants for the hexagonal rows.
LatticeConstants fluidLatticeConstants(const CaseConfig& config, double re);

/// What MpsSolver<Dim> takes of `config`: its method, the fluid's constants, the start of
/// gravity's ramp (−settleTime()) and fluidLatticeConstants at both radii. In 3D the fluid
/// starts on the cubic lattice of l0; particles.packing = "hexagonal" is 2D only.
template <int Dim>
SolverSetup solverSetup(const CaseConfig& config);

/// Displaces every fluid particle by a vector uniform in [−amplitude, amplitude) per
/// coordinate [m], drawn in particle order from std::mt19937_64 seeded with `seed`: the same
/// seed gives the same particles on any platform, another seed another ensemble member.
template <int Dim>
void jitterFluid(Particles<Dim>& p, double amplitude, int seed);

/// The box body `body` fills as built: the bounds of its wall and dummy particles widened by
/// l0/2, i.e. each face of its shapes on the nearest lattice line (a deck at 0.125 m is built
/// at 0.1275 m with l0 = 7.5 mm). NaN bounds when the body has no particle.
template <int Dim>
struct BuiltBounds {
  std::array<double, Dim> min, max;
};
template <int Dim>
BuiltBounds<Dim> builtBounds(const Particles<Dim>& p, int body, double l0);

/// A green-water case's deck and protection as built (builtBounds of the bodies "structure"
/// and "protection"): the deck's surface, and the protection's length lb (up from the deck
/// when vertical, upstream of the structure's front face when horizontal) and thickness tb.
/// NaN where the body has no particle or the case has no protection. `greenmps check` prints
/// them and provenance.json records them, since the probes follow the nominal deck.
struct GreenWaterAsBuilt {
  double deck_height, protection_length, protection_thickness;
};
template <int Dim>
GreenWaterAsBuilt greenWaterAsBuilt(const CaseConfig& config, const Particles<Dim>& p);

/// The guard box of a run: [domain] when given, else the initial particles' bounding box
/// padded by half its largest side. A fluid particle that leaves it is removed.
template <int Dim>
BuiltBounds<Dim> guardBox(const CaseConfig& config, const Particles<Dim>& p);

/// True if point (x, y) is inside the shape (tank: inside its walls, up to max.y, within
/// `layers` l0 of the interior).
bool shapeContains(const Shape& shape, double x, double y, double l0, int layers);

}  // namespace greenmps
