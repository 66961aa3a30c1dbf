// Checkpoints: the particle fields and the run loop's schedule in one binary file, written
// atomically (temporary, fsync, rename), so that `greenmps run --resume` continues exactly.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "case/case_config.hpp"
#include "case/case_writer.hpp"
#include "mps/coarse_state.hpp"
#include "mps/particles.hpp"

namespace greenmps {

/// A checkpoint that cannot be read, or that belongs to another case. what() says which
/// file and why, in one line.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The run loop's state besides the particles: everything the next step and the output
/// schedule depend on. Sample k of the series lies at k · output_interval (likewise for
/// snapshots and checkpoints); the loop keeps the index of the next one.
struct RunState {
  double time = 0.0;         // simulated time after `steps` steps, as the run loop counts it [s]
  double solver_time = 0.0;  // MpsSolver::time(): Σ Δt, which the gravity ramp reads [s]
  std::int64_t steps = 0;
  std::int64_t next_sample = 1;
  std::int64_t next_snapshot = 1;
  std::int64_t next_checkpoint = 1;
  std::int64_t snapshot_index = 0;  // number of the next vtk/particles_NNNNNN.vtu
  std::int64_t samples = 0;         // rows written to every series file (header excluded)
  std::int64_t removed_total = 0;   // fluid particles removed outside the domain
  std::int64_t courant_warnings = 0;
  std::int64_t ppe_failures = 0;  // consecutive unconverged PPE solves
  double iteration_sum = 0.0;     // Σ PPE iterations, for the mean in provenance.json
  double last_speed = 0.0;        // max fluid speed of the last step: the next adaptive Δt
  Point2 domain_lo{0.0, 0.0};     // the out-of-domain guard's box (from the initial state
  Point2 domain_hi{0.0, 0.0};     // when the case gives no [domain] bounds)
  std::int64_t initial_total = 0, initial_fluid = 0, initial_wall = 0, initial_dummy = 0;
};

/// What a checkpoint file holds (its header names the dimension; one of another is refused).
template <int Dim>
struct Checkpoint {
  std::filesystem::path file;  // the file it was read from
  std::string case_name;
  std::string case_text;  // checkpointCaseText() of the case that wrote it
  RunState state;
  Particles<Dim> particles;
  // Positions at the last neighbour-list build (MpsSolver::neighbours().origin()): the
  // resumed solver builds its lists there (MpsSolver::restore), so the rebuild schedule and
  // the particle order it sets stay the uninterrupted run's.
  std::vector<Vec<Dim>> list_origin;
  // The two-level preconditioner's kept coarse operator (MpsSolver::coarseState), which the
  // resumed solver goes on with until the step that would set up a new one.
  CoarseOperatorState coarse;
};

/// The case as the checkpoint compares it: caseToToml() with the checkpoint intervals
/// blanked (they change when checkpoints are written, not what is computed).
std::string checkpointCaseText(const CaseConfig& config);

/// Writes DIR/state.bin atomically: the data goes to DIR/state.bin.tmp, is fsync'ed, the
/// previous state.bin becomes previous.bin, and the temporary is renamed to state.bin (then
/// the folder is fsync'ed). A crash at any moment leaves at least one complete checkpoint.
/// Throws CheckpointError on an I/O error.
template <int Dim>
void writeCheckpoint(const std::filesystem::path& dir, const CaseConfig& config,
                     const RunState& state, const Particles<Dim>& particles,
                     const std::vector<Vec<Dim>>& list_origin,
                     const CoarseOperatorState& coarse = {});

/// Reads DIR/state.bin, or DIR/previous.bin when state.bin is missing or damaged (bad magic,
/// version, size or checksum). Throws CheckpointError when neither is usable.
template <int Dim>
Checkpoint<Dim> readCheckpoint(const std::filesystem::path& dir);

/// Whether DIR holds a checkpoint file (state.bin or previous.bin) to resume from; whether it
/// is usable, readCheckpoint says.
bool hasCheckpoint(const std::filesystem::path& dir);

/// Reads one checkpoint file (state.bin or previous.bin). Throws CheckpointError when it is
/// missing or damaged.
template <int Dim>
Checkpoint<Dim> readCheckpointFile(const std::filesystem::path& file);

/// Throws CheckpointError naming the first differing line when `config` is not the case
/// that wrote `checkpoint`.
template <int Dim>
void checkSameCase(const Checkpoint<Dim>& checkpoint, const CaseConfig& config);

}  // namespace greenmps
