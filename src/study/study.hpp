// Parameter studies (SPEC §7 `greenmps study`): a study file names a base case and the axes to
// vary; the matrix expands into members, each a `greenmps run` of the base case with --set
// overrides into its own run folder. Members already complete are skipped, interrupted ones
// resume from their checkpoint, and the members of a study can also run as a Slurm job array.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "case/case_config.hpp"

namespace greenmps {

struct StudyMember {
  std::string name;                    // labels of its axis values joined by "-"
  std::vector<std::string> overrides;  // KEY=VALUE, in order: study set, matrix set, axes
  std::vector<std::pair<std::string, std::string>> values;  // axis key -> value (TOML text)
  int line = 0;                                             // its [[matrix]] in the study file
};

struct Study {
  std::string file;                  // the study file as given
  std::string name;                  // [study] name
  std::string description;           // [study] description (optional)
  std::filesystem::path base;        // base case, resolved against the study file's folder
  std::filesystem::path output;      // study folder; members in output/<member name>/
  std::vector<StudyMember> members;  // matrix order, duplicates refused
};

/// Reads and expands a study file strictly (unknown keys, wrong types, empty axes, duplicate
/// member names: CaseError with FILE:LINE). Does not load the base case: see loadMembers.
/// `output` is [study] output resolved against the study file's folder, or runs/<name>.
Study loadStudy(const std::string& path);
Study loadStudyFromString(const std::string& text, const std::string& source_name,
                          const std::filesystem::path& folder);

/// Loads the base case with every member's overrides, before anything runs: the first member
/// that does not validate throws CaseError at the study file's matrix line, with the case's
/// own message ("member NAME: FILE:LINE: ..."). Returns the members' cases, in member order.
std::vector<CaseConfig> loadMembers(const Study& study);

/// What a member's run folder holds (provenance.json status, case.toml, checkpoint/).
enum class MemberState {
  missing,    // nothing usable: run from the start
  complete,   // status "completed" with the same case: skip
  resumable,  // "running" or "interrupted" with a checkpoint and the same case: --resume
  failed,     // status "failed": reported, not rerun (delete the folder to rerun it)
  changed,    // the folder holds a run of a different case: refused, never overwritten
};
const char* stateName(MemberState s);
/// `config` is the member's case as loadMembers gives it.
MemberState memberState(const Study& study, const StudyMember& member, const CaseConfig& config);

struct StudyOptions {
  int jobs = 1;                   // members run at once
  int threads = 0;                // threads in all (0: every core), shared evenly between the jobs
  std::vector<std::string> only;  // glob patterns on member names; empty: all
  int member_index = -1;          // run this member only (Slurm array task); -1: all
  bool report = true;             // run the report when the members are done
  bool list = false;              // print the members and their states, run nothing
  std::string executable;         // greenmps itself (default /proc/self/exe)
  std::string report_out;         // default <output>/report
};

/// Runs the study (see the header comment); returns the process exit code: 0 when every
/// selected member is complete (and the report succeeded), 3 when a member failed, 130 when
/// interrupted. Each member's console output goes to <output>/logs/<member>.txt.
int runStudy(const Study& study, const StudyOptions& options);

/// Writes a Slurm job array for the study into `dir`: study.sbatch (one member per task,
/// `greenmps study --member-index $SLURM_ARRAY_TASK_ID`, so tasks skip and resume like the
/// local study), report.sbatch, and submit.sh (the array, then the report as a job that
/// depends on it). `threads` is --cpus-per-task. Returns the paths written.
std::vector<std::filesystem::path> emitSlurm(const Study& study, const std::filesystem::path& dir,
                                             const std::string& study_file,
                                             const std::string& executable, int threads,
                                             const std::vector<std::string>& only);

/// `greenmps report`: the report (tools/report, Python) over run or study folders, given
/// this binary for its facts; returns its exit code.
int runReport(const std::vector<std::string>& dirs, const std::string& out);

/// `greenmps facts [RUN_DIR...]`: prints one JSON object of what the report must not copy
/// from the C++ (docs/study-format.md): the green-water site's defaults (GreenWaterConfig{},
/// h0, resolution and the protection apart), the slats' default angles, and for each run
/// folder its deck as built, from its case.toml's particles. Returns 0, or 2 with a
/// FILE: message on stderr for a folder whose case cannot be read.
int runFacts(const std::vector<std::string>& dirs);

/// A member's run folder: <output>/<member name>.
std::filesystem::path memberFolder(const Study& study, const StudyMember& member);

/// The share of a member's steps done once its log has reached simulated time `logged`
/// (loggedTime): the settling before t = 0 ([settle]) from its notes (logged < 0) and as
/// done once the log has a step line (logged > 0); 0 when the log has neither.
double doneFraction(const CaseConfig& config, double logged);

/// Simulated time reached by a running member: the last step line of its log.txt, or while
/// it settles the last "# settling: t = T s" note (T < 0); 0 when there is neither.
double loggedTime(const std::filesystem::path& log);

/// greenmps itself, for child runs and scripts: `given` when not empty, else /proc/self/exe.
std::string greenmpsExecutable(const std::string& given);

/// `s` as one word for the shell: in single quotes, each ' written as '\''.
std::string shellQuote(const std::string& s);

/// The members selected by glob patterns (all when empty), in matrix order.
std::vector<std::size_t> selectMembers(const Study& study, const std::vector<std::string>& only);

}  // namespace greenmps
