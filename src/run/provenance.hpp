// provenance.json of a run folder: the record of what ran, and its reading back.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "case/case_config.hpp"
#include "case/geometry.hpp"

namespace greenmps {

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
