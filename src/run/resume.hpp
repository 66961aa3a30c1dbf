// What `run` may do with the folder it is given: a fresh run refuses or clears an earlier
// one; a resumed run picks its checkpoint, cuts the series files back to the rows the
// checkpoint had written and removes the snapshots written after it, so that it continues
// the files byte for byte as an uninterrupted run would have written them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "case/case_config.hpp"
#include "run/checkpoint.hpp"
#include "run/series.hpp"

namespace greenmps {

/// The checkpoint a `run --resume` into `dir` continues from, every check made before any
/// file is touched: a checkpoint exists (else "--overwrite starts it again"), it is of the
/// same case, and every probe's series can be cut back to it. When the series end before the
/// newest checkpoint but fit previous.bin (a power cut: only checkpoints are fsync'ed), that
/// one, with `*fallback` saying why (left empty otherwise). Throws CheckpointError.
template <int Dim>
Checkpoint<Dim> checkpointToResume(const std::filesystem::path& dir, const CaseConfig& config,
                                   std::string* fallback);

/// Whether `dir` holds a run: its provenance.json, written when a run starts.
bool holdsRun(const std::filesystem::path& dir);

/// `run` into `dir` without --resume: refuses a folder that holds a run (its provenance.json)
/// unless `overwrite`, which removes the earlier run's series, snapshots, checkpoints and
/// provenance first, so that nothing of it can be mistaken for the new run's (a snapshot past
/// the new run's last, a checkpoint, a series backup a later --resume would read).
void refuseOrClearEarlierRun(const std::filesystem::path& dir, bool overwrite);

/// A series file of a resumed run: keeps the header and the first `rows` rows of what is on
/// disk, then continues. The kept rows are rewritten through SeriesWriter, which prints
/// "%.10g": every kept row is checked to read back and print as the same bytes. The old file
/// is first renamed to NAME.csv.resume, so a crash during the rewrite loses nothing (a later
/// --resume reads the .resume copy). Throws CheckpointError naming the file and the mismatch.
SeriesWriter reopenSeries(const std::filesystem::path& path,
                          const std::vector<std::string>& columns, std::int64_t rows);

/// The checks of reopenSeries (header, row count, rows that read back exactly) on the file
/// it would read (NAME.csv.resume where a crashed rewrite left one, else NAME.csv), without
/// renaming or writing anything: a resume runs them on every series before it touches the
/// folder. Throws CheckpointError as reopenSeries does.
void checkSeriesResumable(const std::filesystem::path& path,
                          const std::vector<std::string>& columns, std::int64_t rows);

/// Removes vtk/particles_NNNNNN.vtu with NNNNNN >= `from`: snapshots of the run past the
/// checkpoint, which the resumed run writes again.
void removeSnapshotsFrom(const std::filesystem::path& vtk, std::int64_t from);

}  // namespace greenmps
