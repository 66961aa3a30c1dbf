// Resource estimates of a case (check, run's memory guard, study progress, Slurm time
// limits): particles, memory and run time from the case alone, before anything is built.
#pragma once

#include <string>

#include "case/case_config.hpp"

namespace greenmps {

/// What a case will cost, estimated from the case alone, before any particle is built:
/// particles from the fluid areas / l0² and the bodies' wetted perimeter × layers / l0, the
/// lattice from the bounding box / l0², bytes from measured bytes per particle and node, and
/// run time from a conservative throughput per thread. Estimates, not promises.
struct ResourceEstimate {
  double particles = 0.0;
  double lattice_nodes = 0.0;
  double bytes = 0.0;
  double steps = 0.0;               // end / step (at least that many with "adapt")
  double seconds_per_thread = 0.0;  // particles × steps / kParticleStepsPerThreadSecond
  std::string largest;              // e.g. fluid "column": the region needing the most particles
  double largest_particles = 0.0;   // how many
  int largest_line = 0;             // its line in the case file
};
// Measured: 1.3 kB on small runs (fixed overheads, docs/reliability.md), 1.10–1.16 kB by the
// bench from 46 000 to 700 000 particles (docs/performance.md); 1.5 kB keeps a margin.
inline constexpr double kBytesPerParticle = 1500.0;
inline constexpr double kBytesPerLatticeNode = 16.0;
inline constexpr double kParticleStepsPerThreadSecond = 2.0e5;
ResourceEstimate estimateResources(const CaseConfig& config);

/// MemTotal of /proc/meminfo [bytes], 0 when unknown.
double physicalMemoryBytes();

/// Throws CaseError (FILE:LINE of the largest region) when the estimate exceeds
/// `limit_bytes`; the message says how to go past it.
void refuseOverMemory(const CaseConfig& config, const ResourceEstimate& estimate,
                      double limit_bytes, const std::string& limit_source);

}  // namespace greenmps
