// Particle data as a structure of arrays; the one place that lists the per-particle fields.
// Sorting, output and checkpoints visit the fields through forEachField().
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "mps/vec.hpp"

namespace greenmps {

/// Particle kinds of the MPS wall model (SPEC §2): fluid particles move; the wall layer
/// touching the fluid is fixed and solved in the PPE; the outer "dummy" layers are fixed,
/// only complete the particle number density and have no pressure equation.
enum class Kind : std::uint8_t { fluid = 0, wall = 1, dummy = 2 };

template <int Dim>
struct Particles {
  std::vector<Vec<Dim>> position;  // [m]
  std::vector<Vec<Dim>> velocity;  // [m/s]
  std::vector<double> pressure;    // [Pa]
  // [Pa] the pressure of the step before, for CG's extrapolated initial guess (float: a
  // guess only moves the iteration count, never the converged result's tolerance)
  std::vector<float> pressure_previous;
  std::vector<double> pnd;  // particle number density (small radius) of the last step
  std::vector<Kind> kind;
  std::vector<std::uint8_t> surface;  // 1 where NPCD marks a free-surface particle
  std::vector<std::int32_t> id;       // stable identity, survives sorting
  std::vector<std::int32_t> body;     // index into CaseConfig::bodies, -1 for fluid
  std::vector<Vec<Dim>> area;         // wall particles: area vector [m^(Dim-1)] of the faces the
                                      // particle exposes, pointing out of the body; 0 otherwise

  // Domain decomposition needs these from the start: particles [0, owned) are this rank's,
  // [owned, owned + ghost) are copies of a neighbour rank's. One rank for now: ghost = 0.
  std::size_t owned = 0;
  std::size_t ghost = 0;

  std::size_t size() const { return position.size(); }

  /// Calls f(name, vector&) for every per-particle field, in a fixed order.
  template <class F>
  void forEachField(F&& f) {
    f("position", position);
    f("velocity", velocity);
    f("pressure", pressure);
    f("pnd", pnd);
    f("kind", kind);
    f("surface", surface);
    f("id", id);
    f("body", body);
    f("area", area);
    f("pressure_previous", pressure_previous);  // added in checkpoint version 4
  }

  /// Appends one particle with every field initialised.
  void add(const Vec<Dim>& x, Kind k, std::int32_t body_index, const Vec<Dim>& u = Vec<Dim>::Zero(),
           const Vec<Dim>& a = Vec<Dim>::Zero()) {
    position.push_back(x);
    velocity.push_back(u);
    pressure.push_back(0.0);
    pnd.push_back(0.0);
    kind.push_back(k);
    surface.push_back(0);
    id.push_back(static_cast<std::int32_t>(id.size()));
    body.push_back(body_index);
    area.push_back(a);
    pressure_previous.push_back(0.0f);
    owned = position.size();
  }

  std::size_t count(Kind k) const {
    std::size_t n = 0;
    for (Kind q : kind) n += (q == k);
    return n;
  }
};

}  // namespace greenmps
