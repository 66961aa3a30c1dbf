// Measurements sampled every output interval. Probes are defined by physical positions and
// scale their search radii with l0, so they stay valid at any spacing (SPEC §4).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "case/case_config.hpp"
#include "case/geometry.hpp"
#include "mps/particles.hpp"

namespace greenmps {

template <int Dim>
class Probe {
 public:
  virtual ~Probe() = default;
  const std::string& name() const { return name_; }
  /// Column headers after "time [s]", each "name [unit]".
  virtual std::vector<std::string> columns() const = 0;
  /// One value per column for the current state.
  virtual std::vector<double> sample(const Particles<Dim>& p) const = 0;

 protected:
  explicit Probe(std::string name) : name_(std::move(name)) {}

 private:
  std::string name_;
};

/// Creates the probe of `config.type`: "force", "pressure", "elevation", "volume", "front".
/// Throws std::invalid_argument listing the valid names for any other type.
template <int Dim>
std::unique_ptr<Probe<Dim>> createProbe(const ProbeConfig& config, const CaseConfig& run_case);

/// Refuses, before anything is run, a probe that would read nothing for the whole run
/// whatever the flow does: a force probe whose region holds none of its body's wall
/// particles, a pressure probe on walls ("wall") with no wall particle within its radius or
/// one inside a body with none within it, and a pressure, elevation or volume probe that lies
/// wholly outside the guard box `guard` (guardBox: the domain, where fluid that leaves it is
/// removed). `p` is the initial state (walls are fixed). Throws CaseError at the probe's line,
/// naming where the probe could measure.
template <int Dim>
void checkProbesCanMeasure(const CaseConfig& config, const Particles<Dim>& p,
                           const BuiltBounds<Dim>& guard);

/// What a probe whose series is 0 in every row (after a run) saw nothing of, for the warning
/// that says so: what can be placed before a run is checked above, but not where the water
/// goes (a pressure point above it, a protection it never reaches).
std::string silentProbeHint(const ProbeConfig& c);

}  // namespace greenmps
