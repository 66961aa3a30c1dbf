// The run loop around the solver: schedule, probes, snapshots, log, progress, guards.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "case/case_config.hpp"
#include "mps/particles.hpp"

namespace greenmps {

struct RunOptions {
  std::filesystem::path out_dir;  // the run folder (created)
  int threads = 0;                // 0: OpenMP default
  std::string command_line;       // recorded in provenance.json
  bool progress = true;           // progress line on stderr
  bool resume = false;            // continue from out_dir/checkpoint/ (SPEC §7 --resume)
  bool overwrite = false;         // replace a run already in out_dir (else refused)
};

struct RunSummary {
  std::string status;  // "completed" | "failed" | "interrupted"
  std::string reason;
  long steps = 0;
  double simulated_time = 0.0;
  double wall_seconds = 0.0;
  double particle_steps_per_second = 0.0;
  std::size_t particles = 0;
  std::vector<std::string> warnings;  // said at the end as well as in log.txt
};

/// A run that ended (completed, failed or interrupted) but could not record it in its
/// provenance.json, which still says "running" (e.g. a full disk). `status` is how it ended.
class RunNotRecorded : public std::runtime_error {
 public:
  RunNotRecorded(const std::string& what, std::string ended)
      : std::runtime_error(what), status(std::move(ended)) {}
  std::string status;
};

/// Runs the case into options.out_dir (SPEC §7 layout). Never throws for a run that goes
/// wrong: a NaN, particles leaving the domain or a signal end the run with a status, a
/// diagnostic in log.txt and a final snapshot, keeping every series row written so far.
/// Throws RunNotRecorded when provenance.json cannot be written at the end.
RunSummary runCase(const CaseConfig& config, const RunOptions& options);

/// Counts of the initial particles by kind, for `check` and the log.
struct ParticleCounts {
  std::size_t total = 0, fluid = 0, wall = 0, dummy = 0;
};
template <int Dim>
ParticleCounts countParticles(const Particles<Dim>& p);

}  // namespace greenmps
