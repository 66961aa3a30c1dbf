// What a resumed run does to its folder: the series files cut back to the rows the
// checkpoint had written, and the snapshots written after it removed, so that the resumed
// run continues the files byte for byte as an uninterrupted run would have written them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "output.hpp"

namespace greenmps {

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
