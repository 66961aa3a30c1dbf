// The study on a cluster: a Slurm job array of members and a report job after it.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "case/case_error.hpp"
#include "run/estimate.hpp"
#include "study/study.hpp"
#include "version.hpp"

namespace greenmps {

namespace fs = std::filesystem;

namespace {

std::string slurmTime(double seconds) {
  const long s = std::max(600L, static_cast<long>(std::ceil(seconds / 60.0)) * 60L);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld-%02ld:%02ld:00", s / 86400, (s / 3600) % 24, (s / 60) % 60);
  return buf;
}

}  // namespace

std::vector<fs::path> emitSlurm(const Study& study, const fs::path& dir,
                                const std::string& study_file, const std::string& executable,
                                int threads, const std::vector<std::string>& only) {
  const std::vector<CaseConfig> configs = loadMembers(study);
  const std::vector<std::size_t> selected = selectMembers(study, only);
  if (selected.empty()) throw CaseError(study.file, 0, "no member of the study matches --only");
  threads = std::max(1, threads);
  // Time limit: the conservative estimate of the slowest member, 1.5 x, at least 10 minutes.
  double longest = 0.0;
  for (std::size_t i : selected) {
    const ResourceEstimate e = estimateResources(configs[i]);
    longest = std::max(longest, e.seconds_per_thread / threads);
  }
  fs::create_directories(dir / "logs");
  const std::string exe = fs::absolute(greenmpsExecutable(executable)).string();
  const std::string file = fs::absolute(study_file).string();
  const std::string logs = fs::absolute(dir / "logs").string();
  std::string select;
  for (const auto& o : only) select += " --only " + shellQuote(o);
  std::string members;
  for (std::size_t k = 0; k < selected.size(); ++k) {
    members += "#   " + std::to_string(k) + "  " + study.members[selected[k]].name + "\n";
  }
  const fs::path array = dir / "study.sbatch";
  {
    std::ofstream out(array);
    out << "#!/bin/bash\n"
        << "# Slurm job array for the greenmps study '" << study.name << "' (" << file << ").\n"
        << "# Written by `greenmps study --emit-slurm`; submit with submit.sh. One member per\n"
        << "# task; a task skips a member already complete and resumes an interrupted one from\n"
        << "# its checkpoint, so resubmitting the array after a time-out or a crash continues.\n"
        << "# Members (array index, name):\n"
        << members << "#SBATCH --job-name=greenmps-" << study.name << "\n"
        << "#SBATCH --array=0-" << selected.size() - 1 << "\n"
        << "#SBATCH --ntasks=1\n"
        << "#SBATCH --cpus-per-task=" << threads << "\n"
        << "#SBATCH --time=" << slurmTime(1.5 * longest) << "\n"
        << "#SBATCH --output=" << logs << "/%x-%a.out\n"
        << "#SBATCH --open-mode=append\n"
        << "# SIGTERM 5 minutes before the limit: the run checkpoints and stops as interrupted.\n"
        << "#SBATCH --signal=B:TERM@300\n"
        << "set -euo pipefail\n"
        << "cd " << shellQuote(fs::current_path().string()) << "\n"
        << "exec " << shellQuote(exe) << " study " << shellQuote(file) << select
        << " --member-index \"${SLURM_ARRAY_TASK_ID:?not a Slurm array task}\""
        << " --threads \"${SLURM_CPUS_PER_TASK:-" << threads << "}\" --no-report\n";
  }
  const fs::path report = dir / "report.sbatch";
  {
    std::ofstream out(report);
    out << "#!/bin/bash\n"
        << "# The report of the study '" << study.name << "', after the array (submit.sh).\n"
        << "#SBATCH --job-name=greenmps-" << study.name << "-report\n"
        << "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n#SBATCH --time=0-00:30:00\n"
        << "#SBATCH --output=" << logs << "/%x.out\n"
        << "set -euo pipefail\n"
        << "cd " << shellQuote(fs::current_path().string()) << "\n"
        << "exec " << shellQuote(exe) << " report "
        << shellQuote(fs::absolute(study.output).string()) << " --out "
        << shellQuote(fs::absolute(study.output / "report").string()) << "\n";
  }
  const fs::path submit = dir / "submit.sh";
  {
    std::ofstream out(submit);
    out << "#!/bin/bash\n"
        << "# Submits the study array, then the report once every task has ended.\n"
        << "set -euo pipefail\n"
        << "here=$(cd \"$(dirname \"$0\")\" && pwd)\n"
        << "array=$(sbatch --parsable \"$here/study.sbatch\")\n"
        << "array=${array%%;*}\n"
        << "report=$(sbatch --parsable --dependency=afterany:$array \"$here/report.sbatch\")\n"
        << "echo \"study array job $array, report job ${report%%;*}\"\n";
  }
  for (const auto& p : {array, report, submit}) {
    fs::permissions(p, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                    fs::perm_options::add);
  }
  return {array, report, submit};
}

}  // namespace greenmps
