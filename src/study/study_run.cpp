// The local study scheduler: each member a `greenmps run` child process, progress and ETA,
// signals forwarded, the manifest, then the report.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "case/case_loader.hpp"
#include "case/geometry.hpp"
#include "run/atomic_file.hpp"
#include "run/checkpoint.hpp"
#include "run/estimate.hpp"
#include "run/folder_lock.hpp"
#include "run/probes.hpp"
#include "run/provenance.hpp"
#include "run/resume.hpp"
#include "study/study.hpp"
#include "version.hpp"

extern char** environ;

namespace greenmps {

namespace fs = std::filesystem;

double doneFraction(const CaseConfig& config, double logged) {
  const double settle = config.settleTime();
  const double total = settle + config.time.end;
  if (total <= 0.0 || logged == 0.0) return 0.0;
  return std::clamp((settle + logged) / total, 0.0, 1.0);
}

double loggedTime(const fs::path& log) {
  std::ifstream in(log, std::ios::binary | std::ios::ate);
  if (!in) return 0.0;
  const std::streamoff size = in.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - 4096);
  in.seekg(from);
  std::string tail(static_cast<std::size_t>(size - from), '\0');
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  double t = 0.0;
  std::istringstream lines(tail);
  std::string line;
  const std::string settling = "# settling: t = ";
  while (std::getline(lines, line)) {
    if (line.compare(0, settling.size(), settling) == 0) {
      std::istringstream fields(line.substr(settling.size()));
      double time = 0.0;
      if (fields >> time) t = time;
      continue;
    }
    if (line.empty() || !std::isdigit(static_cast<unsigned char>(line[0]))) continue;
    std::istringstream fields(line);
    long step = 0;
    double time = 0.0;
    if (fields >> step >> time) t = time;
  }
  return t;
}

namespace {

std::atomic<int> g_study_signal{0};
void onStudySignal(int sig) {
  g_study_signal.store(sig);
}

std::string clock(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  }
  return buf;
}

/// study.json: the study and each member's state. Processes of one study can run side by side
/// (Slurm's array tasks, one member each), so each writes under a lock that waits, and takes
/// the members whose state it does not know to be current (`current` false) from their
/// folders at that moment: the last writer's manifest is then the newest state of every
/// member, not the one it saw at its start (tests/study/test_study.py, "slurm"). A member
/// whose run holds its folder's lock is "running".
void writeManifest(const Study& study, const std::vector<CaseConfig>& configs,
                   const std::vector<MemberState>& states, const std::vector<char>& current) {
  const FolderLock lock(study.output, ".greenmps-manifest.lock", FolderLock::Wait{});
  nlohmann::json j;
  j["study"] = study.name;
  j["description"] = study.description;
  j["study_file"] = fs::absolute(study.file).string();
  j["base"] = fs::absolute(study.base).string();
  j["greenmps"] = std::string(kVersion) + " (" + kGitCommit + ")";
  nlohmann::json members = nlohmann::json::array();
  for (std::size_t i = 0; i < study.members.size(); ++i) {
    const StudyMember& m = study.members[i];
    nlohmann::json e;
    e["name"] = m.name;
    e["folder"] = m.name;
    e["overrides"] = m.overrides;
    nlohmann::json values = nlohmann::json::object();
    for (const auto& [k, v] : m.values) values[k] = v;
    e["values"] = values;
    if (current[i]) {
      e["state"] = stateName(states[i]);
    } else if (FolderLock::heldByAnother(memberFolder(study, m), kRunFolderLock)) {
      e["state"] = "running";
    } else {
      e["state"] = stateName(memberState(study, m, configs[i]));
    }
    members.push_back(e);
  }
  j["members"] = members;
  // Atomic (temporary file and rename): a failed write keeps the earlier study.json whole,
  // and the members' own folders hold their states.
  writeTextFile(study.output / "study.json", j.dump(2) + "\n");
}

}  // namespace

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string greenmpsExecutable(const std::string& given) {
  if (!given.empty()) return given;
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("greenmps") : p.string();
}

namespace {

/// Builds each selected member that will run from the start and checks its probes
/// (checkProbesCanMeasure) before anything launches: a probe that would read nothing, e.g. set
/// by the study for every member, stops the study here instead of failing member after member.
/// A member resumed was checked when it started; one whose estimate is over a quarter of the
/// memory is left to its own run (and its memory guard).
void checkMembersCanMeasure(const Study& study, const std::vector<CaseConfig>& configs,
                            const std::vector<std::size_t>& selected,
                            const std::vector<MemberState>& states) {
  const double budget = 0.25 * physicalMemoryBytes();
  for (std::size_t i : selected) {
    if (states[i] != MemberState::missing) continue;
    if (budget > 0.0 && estimateResources(configs[i]).bytes > budget) continue;
    const StudyMember& m = study.members[i];
    try {
      const Particles<2> p = buildParticles<2>(configs[i]);
      checkProbesCanMeasure(configs[i], p, guardBox(configs[i], p));
    } catch (const std::runtime_error& e) {  // CaseError (FILE:LINE: …) or GeometryError
      throw CaseError(study.file, m.line, "member " + m.name + ": " + e.what());
    }
  }
}

}  // namespace

namespace {

/// The members this call runs: those --only selects, or the one --member-index names among
/// them (throws CaseError).
std::vector<std::size_t> selectedMembers(const Study& study, const StudyOptions& options) {
  std::vector<std::size_t> selected = selectMembers(study, options.only);
  if (selected.empty()) {
    throw CaseError(study.file, 0, "no member of the study matches --only");
  }
  if (options.member_index >= 0) {
    if (static_cast<std::size_t>(options.member_index) >= selected.size()) {
      throw CaseError(study.file, 0,
                      "--member-index " + std::to_string(options.member_index) +
                          " is out of range: the selection has " + std::to_string(selected.size()) +
                          " members (0.." + std::to_string(selected.size() - 1) + ")");
    }
    selected = {selected[static_cast<std::size_t>(options.member_index)]};
  }
  return selected;
}

/// The table of `study --list`: each selected member, its state and its settings. A member
/// whose run holds its folder's lock is running now (this study or another).
void printMembers(const Study& study, const std::vector<std::size_t>& selected,
                  const std::vector<MemberState>& states) {
  std::printf("study %s: %zu members (base %s), folder %s\n", study.name.c_str(),
              study.members.size(), study.base.string().c_str(), study.output.string().c_str());
  for (std::size_t k = 0; k < selected.size(); ++k) {
    const StudyMember& m = study.members[selected[k]];
    std::string sets;
    for (const auto& [key, value] : m.values) sets += " " + key + "=" + value;
    const bool now = FolderLock::heldByAnother(memberFolder(study, m), kRunFolderLock);
    std::printf("%4zu  %-32s %-10s%s\n", k, m.name.c_str(),
                now ? "running" : stateName(states[selected[k]]), sets.c_str());
  }
}

/// Refuses the study when a selected member's folder holds a run of a different case.
void refuseChanged(const Study& study, const std::vector<std::size_t>& selected,
                   const std::vector<MemberState>& states) {
  std::string list;
  for (std::size_t i : selected)
    if (states[i] == MemberState::changed)
      list += (list.empty() ? "" : ", ") + study.members[i].name;
  if (list.empty()) return;
  throw CaseError(study.file, 0,
                  "the run folders of " + list +
                      " hold a run of a different case (the study "
                      "or the base case changed since): move or delete those folders under " +
                      study.output.string() + ", they are never overwritten");
}

/// Starts `greenmps run` of member m as a child, its output appended to `log`; the errno of
/// posix_spawn, or 0 with `pid` set.
int spawnMember(const std::string& exe, const Study& study, const StudyMember& m, int threads,
                bool resume, const std::string& log, pid_t& pid) {
  const fs::path dir = memberFolder(study, m);
  std::vector<std::string> args = {exe,          "run",       study.base.string(),    "--out",
                                   dir.string(), "--threads", std::to_string(threads)};
  for (const auto& o : m.overrides) {
    args.emplace_back("--set");
    args.push_back(o);
  }
  // Not resumable: nothing there, or a run killed before its first checkpoint, which this
  // one replaces (a complete, failed or changed member is never launched).
  if (resume)
    args.emplace_back("--resume");
  else if (holdsRun(dir))
    args.emplace_back("--overwrite");
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                   0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc;
}

/// The threads the study shares between its jobs: --threads, or every core.
int totalThreads(const StudyOptions& options) {
  return options.threads > 0 ? options.threads
                             : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

/// One call's run of its selected members: `jobs` child processes at a time, each member's
/// end recorded in its state, a progress line with the ETA over the work left, signals
/// forwarded to the children.
class Scheduler {
 public:
  Scheduler(const Study& study, const std::vector<CaseConfig>& configs,
            std::vector<MemberState>& states, const StudyOptions& options)
      : study_(study),
        configs_(configs),
        states_(states),
        exe_(greenmpsExecutable(options.executable)),
        jobs_(std::max(1, options.jobs)),
        threads_(std::max(1, totalThreads(options) / jobs_)),
        current_(study.members.size(), 0),
        work_(study.members.size(), 0.0),
        start_fraction_(study.members.size(), 0.0),
        tty_(isatty(STDERR_FILENO) != 0) {}

  /// Queues the selected members that are neither complete nor failed (saying so of those)
  /// and counts the work this call has to do.
  void plan(const std::vector<std::size_t>& selected);
  /// Runs the queue until it is done, a signal arrives or a member cannot be started.
  void run();
  /// Writes study.json: this process's states for the members it ran, the folders' for the
  /// others (all of them when `all_current`, at the start).
  void writeManifest(bool all_current) {
    greenmps::writeManifest(study_, configs_, states_,
                            all_current ? std::vector<char>(states_.size(), 1) : current_);
  }
  /// Prints the closing line and returns the study's exit code before the report: 130 when
  /// interrupted or not every member started, 3 when one failed (throws when a member could
  /// not be started).
  int finish();

 private:
  struct Running {
    std::size_t member;
    pid_t pid;
  };
  const char* cr() const { return tty_ ? "\r\033[K" : ""; }
  fs::path logOf(const StudyMember& m) const { return study_.output / "logs" / (m.name + ".txt"); }
  double loggedFraction(std::size_t i) const {
    return doneFraction(configs_[i],
                        loggedTime(memberFolder(study_, study_.members[i]) / "log.txt"));
  }
  void launchWhileRoom();
  void reap();
  void recordEnd(std::size_t i, int code);
  void progress();

  const Study& study_;
  const std::vector<CaseConfig>& configs_;
  std::vector<MemberState>& states_;
  const std::string exe_;
  const int jobs_, threads_;
  // current_[i]: states_[i] is the member's state now, i.e. this process ran it; the others
  // are another process's to change.
  std::vector<char> current_;
  // Work of each member (particle-steps, estimated) for the progress line and ETA; a resumed
  // member counts from the fraction it had reached.
  std::vector<double> work_, start_fraction_;
  std::vector<std::size_t> queue_;
  std::vector<Running> running_;
  std::size_t next_ = 0;
  int completed_ = 0, skipped_ = 0, failed_ = 0, interrupted_ = 0;
  double total_work_ = 0.0, done_work_ = 0.0, last_progress_ = -1e9;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  bool forwarded_ = false;
  std::string spawn_error_;  // a member that could not be started: launch no more
  const bool tty_;
};

void Scheduler::plan(const std::vector<std::size_t>& selected) {
  for (std::size_t i : selected) {
    const CaseConfig& c = configs_[i];
    const ResourceEstimate e = estimateResources(c);
    work_[i] = e.particles * e.steps;
    const StudyMember& m = study_.members[i];
    if (states_[i] == MemberState::complete) {
      ++skipped_;
      std::fprintf(stderr, "study: %s is complete: skipped\n", m.name.c_str());
    } else if (states_[i] == MemberState::failed) {
      std::string reason;
      runStatus(memberFolder(study_, m), &reason);
      ++failed_;
      std::fprintf(stderr,
                   "study: %s failed earlier (%s): not rerun; delete %s to run it again (or, "
                   "when the failure was not the run's own, a full disk, continue it: the "
                   "command_line of its provenance.json with --resume)\n",
                   m.name.c_str(), reason.c_str(), memberFolder(study_, m).string().c_str());
    } else {
      queue_.push_back(i);
    }
  }
  // A resumable member has only the rest of its run to do: the progress line and the ETA
  // count the work this call does (a member resumed at 67 % is a third of its work).
  for (std::size_t i : queue_) {
    if (states_[i] == MemberState::resumable)
      start_fraction_[i] = std::clamp(loggedFraction(i), 0.0, 1.0);
    total_work_ += work_[i] * (1.0 - start_fraction_[i]);
  }
}

void Scheduler::run() {
  std::signal(SIGINT, onStudySignal);
  std::signal(SIGTERM, onStudySignal);
  g_study_signal.store(0);
  t0_ = std::chrono::steady_clock::now();
  std::fprintf(stderr,
               "study %s: %zu member(s) to run, %d complete, %d failed; %d job(s) x %d thread(s)\n",
               study_.name.c_str(), queue_.size(), skipped_, failed_, jobs_, threads_);
  // After a signal nothing more is launched: the loop ends once the running members have
  // stopped, even with members not started (they stay "to run" for the next call).
  while ((next_ < queue_.size() && !g_study_signal.load() && spawn_error_.empty()) ||
         !running_.empty()) {
    const int sig = g_study_signal.load();
    if (sig && !forwarded_) {
      // Stop launching; let every running member checkpoint and stop (run handles the signal).
      for (const auto& r : running_) kill(r.pid, SIGTERM);
      forwarded_ = true;
      std::fprintf(stderr,
                   "\nstudy: signal %d: members stop at a checkpoint; rerun the study "
                   "to resume them\n",
                   sig);
    }
    if (!sig) launchWhileRoom();
    reap();
    progress();
    if (!running_.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

void Scheduler::launchWhileRoom() {
  while (spawn_error_.empty() && next_ < queue_.size() &&
         running_.size() < static_cast<std::size_t>(jobs_)) {
    const std::size_t i = queue_[next_++];
    const StudyMember& m = study_.members[i];
    const bool resume = states_[i] == MemberState::resumable;
    const std::string log = logOf(m).string();
    pid_t pid = 0;
    if (const int rc = spawnMember(exe_, study_, m, threads_, resume, log, pid); rc != 0) {
      // (e.g. the binary being rebuilt): the members already running are seen to their end
      // and recorded; this one and the rest stay "to run" for the next call.
      --next_;
      spawn_error_ = "cannot start " + exe_ + ": " + std::strerror(rc);
      std::fprintf(stderr, "%sstudy: %s; no more members are started\n", cr(),
                   spawn_error_.c_str());
      return;
    }
    running_.push_back({i, pid});
    std::fprintf(stderr, "%sstudy: %s %s (log %s)\n", cr(), resume ? "resuming" : "starting",
                 m.name.c_str(), log.c_str());
  }
}

void Scheduler::reap() {
  for (auto it = running_.begin(); it != running_.end();) {
    int status = 0;
    const pid_t r = waitpid(it->pid, &status, WNOHANG);
    if (r == 0) {
      ++it;
      continue;
    }
    const int code = r < 0 ? -1 : WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    recordEnd(it->member, code);
    it = running_.erase(it);
  }
}

void Scheduler::recordEnd(std::size_t i, int code) {
  const StudyMember& m = study_.members[i];
  std::string reason;
  const std::string st = runStatus(memberFolder(study_, m), &reason);
  done_work_ += work_[i] * (1.0 - start_fraction_[i]);
  if (code == 0 && st == "completed") {
    ++completed_;
    states_[i] = MemberState::complete;
    std::fprintf(stderr, "%sstudy: %s complete\n", cr(), m.name.c_str());
  } else if (st == "interrupted" || code == 130) {
    // A member stopped while settling before t = 0 ([settle]) has no checkpoint: it is run
    // again at the next call.
    ++interrupted_;
    const bool resumable = hasCheckpoint(memberFolder(study_, m) / "checkpoint");
    states_[i] = resumable ? MemberState::resumable : MemberState::missing;
    std::fprintf(stderr, "%sstudy: %s interrupted (%s at the next call)\n", cr(), m.name.c_str(),
                 resumable ? "resumed" : "run again");
  } else if ((st != "failed" && code > 128) || (st == "running" && code != 0)) {
    // Stopped, not failed: killed by a signal before its own handler could record it (a
    // SIGTERM while it was still building its particles, the kernel's OOM killer), or ended
    // without recording its end (provenance.json could not be written: a full disk). Its
    // last checkpoint is whole: it goes on from it, or from the start, at the next call.
    ++interrupted_;
    const bool resumable = hasCheckpoint(memberFolder(study_, m) / "checkpoint");
    states_[i] = resumable ? MemberState::resumable : MemberState::missing;
    const std::string how = code > 128 ? "by signal " + std::to_string(code - 128)
                                       : "without recording its end (exit " + std::to_string(code) +
                                             ", e.g. a full disk: see " + logOf(m).string() + ";";
    std::fprintf(stderr, "%sstudy: %s stopped %s%s%s at the next call)\n", cr(), m.name.c_str(),
                 how.c_str(), code > 128 ? " (" : " ", resumable ? "resumed" : "run again");
  } else {
    ++failed_;
    states_[i] = MemberState::failed;
    std::fprintf(stderr, "%sstudy: %s FAILED (exit %d%s%s): see %s\n", cr(), m.name.c_str(), code,
                 reason.empty() ? "" : ", ", reason.c_str(), logOf(m).string().c_str());
  }
  current_[i] = 1;
}

void Scheduler::progress() {
  const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  if (now - last_progress_ < (tty_ ? 1.0 : 30.0) || (running_.empty() && next_ >= queue_.size()))
    return;
  last_progress_ = now;
  double partial = 0.0;
  std::string members;
  for (const auto& r : running_) {
    const double f = loggedFraction(r.member);
    partial += work_[r.member] * std::max(0.0, f - start_fraction_[r.member]);
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s%s %.0f%%", members.empty() ? "" : ", ",
                  study_.members[r.member].name.c_str(), 100.0 * f);
    members += buf;
  }
  const double done = done_work_ + partial;
  const double eta = done > 0 ? now * (total_work_ - done) / done : -1.0;
  std::fprintf(stderr,
               "%sstudy %s: %d/%zu done, running [%s], %.0f%% of the work, elapsed %s, ETA %s%s",
               cr(), study_.name.c_str(), completed_, queue_.size(), members.c_str(),
               total_work_ > 0 ? 100.0 * done / total_work_ : 0.0, clock(now).c_str(),
               clock(eta).c_str(), tty_ ? "" : "\n");
}

int Scheduler::finish() {
  const std::size_t not_started = queue_.size() - next_;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  std::fprintf(stderr,
               "%sstudy %s: %d run to completion, %d skipped (complete), %d failed, %d "
               "interrupted, %zu not started; %s\n",
               cr(), study_.name.c_str(), completed_, skipped_, failed_, interrupted_, not_started,
               clock(wall).c_str());
  if (!spawn_error_.empty())
    throw std::runtime_error(spawn_error_ + " (" + std::to_string(not_started) +
                             " member(s) not started)");
  if (g_study_signal.load() || interrupted_ > 0 || not_started > 0) return 130;
  return failed_ > 0 ? 3 : 0;
}

}  // namespace

int runStudy(const Study& study, const StudyOptions& options) {
  // Every member, before anything runs (throws CaseError).
  const std::vector<CaseConfig> configs = loadMembers(study);
  const std::vector<std::size_t> selected = selectedMembers(study, options);
  std::vector<MemberState> states(study.members.size(), MemberState::missing);
  for (std::size_t i = 0; i < study.members.size(); ++i) {
    states[i] = memberState(study, study.members[i], configs[i]);
  }
  const bool any_changed = std::any_of(selected.begin(), selected.end(), [&](std::size_t i) {
    return states[i] == MemberState::changed;
  });
  if (options.list || any_changed) printMembers(study, selected, states);
  refuseChanged(study, selected, states);
  if (options.list) return 0;
  checkMembersCanMeasure(study, configs, selected, states);

  // One study process at a time launches the members of a folder: a second one would start
  // the same members (refused by their run folders' locks) and record them as failed. Slurm's
  // array tasks (--member-index) each run one member of their own and take no study lock.
  std::optional<FolderLock> lock;
  if (options.member_index < 0) {
    lock.emplace(study.output, ".greenmps-study.lock", "study",
                 "wait for it to end (its members are running), or stop it first");
  }
  fs::create_directories(study.output / "logs");
  Scheduler scheduler(study, configs, states, options);
  scheduler.writeManifest(true);  // every state as just read from the folders
  scheduler.plan(selected);
  scheduler.run();
  scheduler.writeManifest(false);
  int rc = scheduler.finish();
  if (rc == 130) return rc;
  if (options.report && options.member_index < 0) {
    const std::string out =
        options.report_out.empty() ? (study.output / "report").string() : options.report_out;
    const int report_rc = runReport({study.output.string()}, out);
    if (report_rc != 0 && rc == 0) rc = report_rc;
  }
  return rc;
}

}  // namespace greenmps
