// Measurements sampled every output interval. Probes are defined by physical positions and
// scale their search radii with l0, so they stay valid at any spacing (SPEC §4).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "case_config.hpp"
#include "particles.hpp"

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

}  // namespace greenmps
