// The run loop around the solver: schedule, probes, snapshots, log, progress, guards.
#pragma once

#include <filesystem>
#include <string>

#include "case_config.hpp"
#include "particles.hpp"

namespace greenmps {

struct RunOptions {
  std::filesystem::path out_dir;  // the run folder (created)
  int threads = 0;                // 0: OpenMP default
  std::string command_line;       // recorded in provenance.json
  bool progress = true;           // progress line on stderr
  bool resume = false;            // continue from out_dir/checkpoint/ (SPEC §7 --resume)
};

struct RunSummary {
  std::string status;  // "completed" | "failed" | "interrupted"
  std::string reason;
  long steps = 0;
  double simulated_time = 0.0;
  double wall_seconds = 0.0;
  double particle_steps_per_second = 0.0;
  std::size_t particles = 0;
};

/// Runs the case into options.out_dir (SPEC §7 layout). Never throws for a run that goes
/// wrong: a NaN, particles leaving the domain or a signal end the run with a status, a
/// diagnostic in log.txt and a final snapshot, keeping every series row written so far.
RunSummary runCase(const CaseConfig& config, const RunOptions& options);

/// Counts of the initial particles by kind, for `check` and the log.
struct ParticleCounts {
  std::size_t total = 0, fluid = 0, wall = 0, dummy = 0;
};
ParticleCounts countParticles(const Particles<2>& p);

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
inline constexpr double kBytesPerParticle = 1500.0;  // measured 1.3 kB (docs/reliability.md)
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
