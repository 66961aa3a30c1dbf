// Run-folder writers: VTU snapshots with a .pvd index, CSV time series, provenance.json.
// Hand-written VTU (raw appended binary): a few dozen lines, no VTK dependency in the core,
// and the fastest format ParaView reads.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "case/case_config.hpp"
#include "case/geometry.hpp"
#include "mps/particles.hpp"

namespace greenmps {

/// Writes the particles as a VTK UnstructuredGrid of vertex cells (raw appended binary,
/// little-endian, UInt64 header). Point data: velocity (3 comp.), pressure, pnd, kind,
/// surface, body, id. Points always have 3 coordinates (z = 0 in 2D). Atomic: written to a
/// temporary name and renamed.
template <int Dim>
void writeVtu(const std::filesystem::path& path, const Particles<Dim>& particles, double time);

/// The ParaView collection file listing snapshots with their times.
class PvdIndex {
 public:
  explicit PvdIndex(std::filesystem::path path) : path_(std::move(path)) {}
  /// Adds a snapshot (file name relative to the .pvd's folder) and rewrites the index.
  void add(double time, const std::string& file);
  /// Drops entries later than `time` (used when a run resumes).
  void truncateAfter(double time);

 private:
  void write() const;
  std::filesystem::path path_;
  std::vector<std::pair<double, std::string>> entries_;
};

/// One CSV time series: header "time [s],name [unit],...", one row per sample, flushed as
/// written so that a crash loses nothing already sampled. Numbers use "%.10g" so output is
/// byte-identical for identical values.
class SeriesWriter {
 public:
  SeriesWriter(const std::filesystem::path& path, const std::vector<std::string>& columns);
  ~SeriesWriter();
  SeriesWriter(const SeriesWriter&) = delete;
  SeriesWriter& operator=(const SeriesWriter&) = delete;
  SeriesWriter(SeriesWriter&& other) noexcept;
  SeriesWriter& operator=(SeriesWriter&&) = delete;
  /// Writes a row; values.size() must equal columns.size().
  void write(double time, const std::vector<double>& values);

 private:
  std::FILE* file_ = nullptr;
  std::size_t columns_ = 0;
  std::filesystem::path path_;  // for the error that names it
};

/// What a series file holds, read back from it (so that a resumed run counts the rows an
/// earlier segment wrote): its rows, the last row's time, and whether every value after the
/// time column is 0, as a probe that read nothing all run writes. Throws if unreadable.
struct SeriesReadback {
  std::size_t rows = 0;
  double last_time = 0.0;
  bool all_zero = true;
};
SeriesReadback readBackSeries(const std::filesystem::path& path);

/// One stretch of a run by one process: the fresh start, or a --resume up to its end or its
/// interruption. A run resumed n times has n + 1 segments, each with the build that computed it.
struct RunSegment {
  std::string git_commit;
  int threads = 1;
  std::string start_time;  // ISO 8601 UTC
  std::string end_time;    // empty while running, or when the process died
  double wall_seconds = 0.0;
  long step_from = 0;  // -1: not known (a provenance.json written before segments were kept)
  long step_to = 0;
  std::string status;  // as Provenance::status; "killed" for one that ended without a word
};

struct Provenance {
  std::string status;  // "running" | "completed" | "failed" | "interrupted"
  std::string reason;  // why it failed or was interrupted, empty otherwise
  std::string case_file;
  std::string case_name;
  std::string command_line;
  int threads = 1;
  std::string host;
  std::string start_time;  // ISO 8601 UTC
  std::string end_time;
  double wall_seconds = 0.0;
  std::size_t particles = 0;
  std::size_t fluid = 0;
  std::size_t wall = 0;
  std::size_t dummy = 0;
  long steps = 0;
  double simulated_time = 0.0;
  double particle_steps_per_second = 0.0;
  double mean_ppe_iterations = 0.0;
  const GreenWaterConfig* green_water = nullptr;  // written as "green_water" when set
  GreenWaterAsBuilt as_built{};  // with green_water: its "as_built" (greenWaterAsBuilt)
  long step_from = 0;            // the step this process started from (0, or the checkpoint's)
  std::vector<RunSegment> earlier_segments;  // of a resumed run: from its provenance.json
};

/// Writes provenance.json atomically: version, git commit, compiler and build type are added
/// from the build. "wall_seconds", "threads", "steps per second" are this process's;
/// "segments" lists the earlier segments and this one, "wall_seconds_total" sums them.
void writeProvenance(const std::filesystem::path& path, const Provenance& provenance);

/// Writes `text` to `path` atomically (a temporary file renamed over it): a full disk or a
/// crash leaves the earlier file whole. Throws std::runtime_error naming the file.
void writeTextFile(const std::filesystem::path& path, const std::string& text);

/// The segments recorded in an existing provenance.json, for a run about to resume: its
/// "segments", or for a file from before them one segment made of its top-level fields
/// (step_from -1). A segment still "running" there is "killed" (its process is gone). A
/// missing or unreadable file gives none and sets `problem` to why.
std::vector<RunSegment> readSegments(const std::filesystem::path& path, std::string& problem);

/// Current UTC time as "YYYY-MM-DDTHH:MM:SSZ".
std::string utcNow();

/// The "status" of a run folder's provenance.json ("" when absent or unreadable), and its
/// "reason" into `reason` when given.
std::string runStatus(const std::filesystem::path& dir, std::string* reason = nullptr);

}  // namespace greenmps
