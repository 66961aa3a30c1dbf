// Run loop: fixed or Courant-adapted Δt, sampling on an exact output schedule, VTU
// snapshots, checkpoints and --resume, per-step log, progress line, and guards that stop a
// run with a diagnosis.
#include "run.hpp"

#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "case_loader.hpp"
#include "checkpoint.hpp"
#include "diagnose.hpp"
#include "folder_lock.hpp"
#include "geometry.hpp"
#include "output.hpp"
#include "parallel.hpp"
#include "probes.hpp"
#include "resume.hpp"
#include "solver.hpp"

namespace greenmps {

namespace {

namespace fs = std::filesystem;

std::atomic<int> g_signal{0};
extern "C" void onSignal(int sig) {
  g_signal.store(sig);
}

std::string hostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

std::string formatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--:--";
  const long s = std::lround(seconds);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

std::string format(const char* fmt, double a, double b = 0.0) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

/// Removes the fluid particles outside [lo, hi]; returns how many (and logs where).
std::size_t removeOutside(Particles<2>& p, const Vec<2>& lo, const Vec<2>& hi, double time,
                          std::ostream& log) {
  std::vector<std::size_t> keep;
  keep.reserve(p.size());
  std::size_t removed = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& x = p.position[i];
    const bool out =
        p.kind[i] == Kind::fluid &&
        (!x.allFinite() || (x.array() < lo.array()).any() || (x.array() > hi.array()).any());
    if (out) {
      ++removed;
      log << "# t=" << time << " s: fluid particle id " << p.id[i] << " left the domain at ("
          << x[0] << ", " << x[1] << ") and was removed\n";
    } else {
      keep.push_back(i);
    }
  }
  if (removed == 0) return 0;
  p.forEachField([&](const char*, auto& field) {
    for (std::size_t k = 0; k < keep.size(); ++k) field[k] = field[keep[k]];
    field.resize(keep.size());
  });
  p.owned = p.size();
  return removed;
}

/// Whether `t` has reached the next multiple of `interval` counted by `next` (within half a
/// step), advancing `next` past t when it has.
bool due(double t, double interval, double dt, std::int64_t& next) {
  if (interval <= 0 || t < static_cast<double>(next) * interval - 0.5 * dt) return false;
  while (static_cast<double>(next) * interval - 0.5 * dt <= t) ++next;
  return true;
}

/// One run of a case into its folder: opening (fresh or resumed), the step loop with its
/// schedule and guards, and the closing record. runCase() is construct + run().
class RunLoop {
 public:
  RunLoop(const CaseConfig& config, const RunOptions& options);
  RunSummary run();

 private:
  FolderLock lock_;  // first: DIR/.greenmps.lock is held before anything in DIR is read
  void openFolder();
  void buildOrRestore();
  void writeHeader();
  void openSeries();
  void reinitialize(double solver_time, const std::vector<Vec<2>>& list_origin,
                    const CoarseOperatorState* coarse = nullptr);
  void sample(double t);
  void snapshot(double t);
  void checkpoint(const char* why);
  /// [settle]: the steps before t = 0, fluid velocities damped, then the clock set to 0;
  /// false when the run must stop (summary_ says why).
  bool settle();
  /// One step with its guards; false when the run must stop (summary_ says why).
  bool advance();
  /// Fails the run on a non-finite state `at` ("at t = … s (step N)"), naming the particle.
  void failNonFinite(const std::string& at);
  /// Counts a step's PPE failure; true (the run failed) at method.ppe_max_failures in a row,
  /// the last `last` ("at t = … s, step N").
  bool tooManyPpeFailures(const StepInfo& info, const std::string& last);
  /// The positions at the start of a step, by particle id, for a non-finite state's diagnosis.
  void keepStartPositions();
  /// Removes the fluid particles outside the domain at t; false (the run failed) once more
  /// than domain.max_outside_fraction of the fluid has gone.
  bool removeLeavers(double t);
  /// The guards on the step just taken; false (and summary_ set) when the run must stop.
  bool guard(const StepInfo& info, double previous_speed);
  void keepSchedule(double dt);
  void progress(double now);
  void finish(double wall);
  std::string describeFastest() const;
  /// Flushes log.txt. A write that failed (a full disk) is said once on stderr and the
  /// stream made writable again, so that the log goes on, with a line saying so, once it
  /// can be written: an ofstream would otherwise stay silent for the rest of the run.
  void flushLog();
  void fail(std::string reason) {
    summary_.status = "failed";
    summary_.reason = std::move(reason);
    // A fixed step that outran the Courant limit before the failure is the likeliest cause
    // (docs/study/history.md: C4 at h1/l0 = 64 with the paper's step): name it and the cure.
    if (tc_.courant_action == "warn" && st_.courant_warnings > 0)
      summary_.reason += "; before it, the Courant number exceeded time.courant_max = " +
                         format("%g", tc_.courant_max) + " in " +
                         std::to_string(st_.courant_warnings) +
                         " step(s) (warnings in log.txt): --set time.courant_action=adapt "
                         "shortens the step only where it would";
  }

  // Speed-jump diagnosis: a factor over the previous step's largest speed, ignored while the
  // flow is slow (Courant number below the threshold: nothing can blow up there yet).
  static constexpr double kSpeedJump = 2.0;
  static constexpr double kJumpMinCourant = 0.05;

  const CaseConfig& config_;
  const RunOptions& options_;
  const TimeConfig& tc_;
  const fs::path dir_;
  const double l0_;
  const bool adapt_;
  std::optional<Checkpoint> resumed_;
  std::ofstream log_;
  RunState st_;
  Particles<2> p_;
  std::optional<MpsSolver<2>> solver_;
  Provenance prov_;
  std::vector<std::unique_ptr<Probe<2>>> probes_;
  std::vector<SeriesWriter> series_;
  std::optional<PvdIndex> pvd_;
  RunSummary summary_;
  std::vector<Vec<2>> start_position_;
  Vec<2> lo_, hi_;
  double wall0_ = 0.0, last_progress_ = 0.0, last_checkpoint_wall_ = 0.0;
  double steps_wall0_ = 0.0;  // wall time the steps from t = 0 (or the resume) began
  long settled_steps_ = 0;    // steps of settling this call took
  double t_begin_ = 0.0;
  double checkpoint_time_ = -1.0;  // simulated time of the newest checkpoint; < 0: none yet
  double log_gap_from_ = -1.0;     // when log.txt's writes began to fail; < 0: they do not
  std::int64_t steps_begin_ = 0;
  int speed_jump_warnings_ = 0;
  bool tty_ = false;
  bool settling_ = false;    // in settle(), and after a stop there: no time on the run's axis
  std::string resume_note_;  // why the resume fell back to previous.bin, for log.txt
};

RunLoop::RunLoop(const CaseConfig& config, const RunOptions& options)
    : lock_(options.out_dir, kRunFolderLock, "run",
            "wait for it to end, or give this run another --out"),
      config_(config),
      options_(options),
      tc_(config.time),
      dir_(options.out_dir),
      l0_(config.particles.spacing),
      adapt_(config.time.courant_action == "adapt") {
  setThreadCount(options.threads);
  // Everything that can refuse a run or a resume is checked before a file is touched: the
  // particles are built (and the probes checked against them) before an earlier run in the
  // folder is cleared.
  if (options.resume) {
    resumed_ = checkpointToResume(dir_, config, &resume_note_);
    if (!resume_note_.empty())
      std::fprintf(stderr, "greenmps: warning: %s\n", resume_note_.c_str());
  } else {
    p_ = buildParticles(config_);
    const BuiltBounds guard = guardBox(config_, p_);
    st_.domain_lo = guard.min;
    st_.domain_hi = guard.max;
    checkProbesCanMeasure(config_, p_, guard);
    refuseOrClearEarlierRun(dir_, options.overwrite);
  }
  openFolder();
  buildOrRestore();
  writeHeader();
  openSeries();
  lo_ = Vec<2>(st_.domain_lo[0], st_.domain_lo[1]);
  hi_ = Vec<2>(st_.domain_hi[0], st_.domain_hi[1]);
  summary_.particles = static_cast<std::size_t>(st_.initial_total);
  summary_.status = "completed";
}

void RunLoop::openFolder() {
  fs::create_directories(dir_ / "series");
  fs::create_directories(dir_ / "vtk");
  fs::create_directories(dir_ / "checkpoint");
  writeTextFile(dir_ / "case.toml", caseToToml(config_));
  log_.open(dir_ / "log.txt", resumed_ ? std::ios::app : std::ios::trunc);
  log_.setf(std::ios::scientific);
  log_.precision(6);
}

void RunLoop::buildOrRestore() {
  if (resumed_) {
    st_ = resumed_->state;
    p_ = std::move(resumed_->particles);
  } else {  // p_ and the guard box were made by the constructor
    const ParticleCounts c = countParticles(p_);
    st_.initial_total = static_cast<std::int64_t>(c.total);
    st_.initial_fluid = static_cast<std::int64_t>(c.fluid);
    st_.initial_wall = static_cast<std::int64_t>(c.wall);
    st_.initial_dummy = static_cast<std::int64_t>(c.dummy);
  }
  solver_.emplace(config_);
  if (resumed_)
    reinitialize(st_.solver_time, resumed_->list_origin, &resumed_->coarse);
  else  // a settling run starts before t = 0 (settle())
    solver_->initialize(p_, -config_.settleTime());
}

// restore() recomputes pnd and the free-surface flags; keep the checkpoint's (and, after a
// removal, the step's) so that the state is exactly the uninterrupted run's.
void RunLoop::reinitialize(double solver_time, const std::vector<Vec<2>>& list_origin,
                           const CoarseOperatorState* coarse) {
  const std::vector<double> pnd = p_.pnd;
  const std::vector<std::uint8_t> surface = p_.surface;
  solver_->restore(p_, solver_time, list_origin, coarse);
  p_.pnd = pnd;
  p_.surface = surface;
}

void RunLoop::writeHeader() {
  prov_.status = "running";
  prov_.case_file = config_.source_file;
  prov_.case_name = config_.name;
  prov_.green_water = config_.green_water ? &*config_.green_water : nullptr;
  if (config_.green_water) prov_.as_built = greenWaterAsBuilt(config_, p_);
  prov_.command_line = options_.command_line;
  prov_.threads = threadCount();
  prov_.host = hostName();
  prov_.start_time = utcNow();
  prov_.particles = static_cast<std::size_t>(st_.initial_total);
  prov_.fluid = static_cast<std::size_t>(st_.initial_fluid);
  prov_.wall = static_cast<std::size_t>(st_.initial_wall);
  prov_.dummy = static_cast<std::size_t>(st_.initial_dummy);
  prov_.step_from = static_cast<long>(st_.steps);
  prov_.steps = prov_.step_from;
  std::string segments_problem;
  if (resumed_) prov_.earlier_segments = readSegments(dir_ / "provenance.json", segments_problem);
  writeProvenance(dir_ / "provenance.json", prov_);

  if (resumed_) {
    log_ << "# resumed from " << resumed_->file.string() << " at t=" << st_.time << " s, step "
         << st_.steps << ": series kept to " << st_.samples << " rows, snapshots to "
         << st_.snapshot_index << "; command: " << options_.command_line << "\n"
         << "# threads: " << prov_.threads << "\n";
    if (!resume_note_.empty()) log_ << "# warning: " << resume_note_ << "\n";
    if (!segments_problem.empty())
      log_ << "# the earlier segments' wall times are not known (" << segments_problem
           << "): provenance.json lists this segment only\n";
  } else {
    log_ << "# greenmps run of " << config_.source_file << " (case " << config_.name << ")\n"
         << "# particles: total=" << st_.initial_total << " fluid=" << st_.initial_fluid
         << " wall=" << st_.initial_wall << " dummy=" << st_.initial_dummy << "\n"
         << "# threads: " << prov_.threads << "\n"
         << "# lattice: pnd0(small)=" << solver_->small().pnd0
         << " pnd0(large)=" << solver_->large().pnd0
         << " lambda0(large)=" << solver_->large().lambda0 << " m^2\n"
         << "# columns: step time[s] dt[s] ppe_iterations ppe_residual unknowns free_surface "
            "max_speed[m/s] courant\n";
  }
  flushLog();
}

void RunLoop::openSeries() {
  for (const auto& pc : config_.probes) {
    probes_.push_back(createProbe<2>(pc, config_));
    const fs::path path = dir_ / "series" / (pc.name + ".csv");
    if (resumed_)
      series_.push_back(reopenSeries(path, probes_.back()->columns(), st_.samples));
    else
      series_.emplace_back(path, probes_.back()->columns());
  }
  pvd_.emplace(dir_ / "vtk" / "particles.pvd");
  if (resumed_) {
    pvd_->truncateAfter(st_.time);
    removeSnapshotsFrom(dir_ / "vtk", st_.snapshot_index);
  }
}

void RunLoop::sample(double t) {
  for (std::size_t k = 0; k < probes_.size(); ++k) series_[k].write(t, probes_[k]->sample(p_));
  ++st_.samples;
}

void RunLoop::snapshot(double t) {
  if (!config_.output.vtk) return;
  char name[64];
  std::snprintf(name, sizeof(name), "particles_%06ld.vtu", static_cast<long>(st_.snapshot_index++));
  writeVtu<2>(dir_ / "vtk" / name, p_, t);
  pvd_->add(t, name);
}

void RunLoop::checkpoint(const char* why) {
  try {
    st_.solver_time = solver_->time();
    writeCheckpoint(dir_ / "checkpoint", config_, st_, p_, solver_->neighbours().origin(),
                    solver_->coarseState());
    checkpoint_time_ = st_.time;
    log_ << "# checkpoint (" << why << ") at t=" << st_.time << " s, step " << st_.steps << "\n";
  } catch (const std::exception& e) {
    // The previous checkpoint survives; the run goes on.
    log_ << "# warning: checkpoint failed: " << e.what() << "\n";
    std::fprintf(stderr, "greenmps: warning: checkpoint failed: %s\n", e.what());
    last_checkpoint_wall_ = omp_get_wtime();
    return;
  }
  // provenance.json follows the checkpoint, so that a process killed after it still leaves
  // the steps and wall time of the state a --resume continues from.
  prov_.steps = static_cast<long>(st_.steps);
  prov_.simulated_time = st_.time;
  prov_.wall_seconds = omp_get_wtime() - wall0_;
  try {
    writeProvenance(dir_ / "provenance.json", prov_);
  } catch (const std::exception& e) {
    log_ << "# warning: provenance.json not updated after the checkpoint: " << e.what() << "\n";
  }
  last_checkpoint_wall_ = omp_get_wtime();
}

void RunLoop::flushLog() {
  log_.flush();
  if (log_) {
    if (log_gap_from_ >= 0.0) {
      log_ << "# log.txt written again at t=" << st_.time
           << " s: its writes failed from t=" << log_gap_from_
           << " s, lines of that time may be missing\n";
      log_.flush();
      if (log_) log_gap_from_ = -1.0;
    }
    return;
  }
  if (log_gap_from_ < 0.0) {
    log_gap_from_ = st_.time;
    std::fprintf(stderr,
                 "greenmps: warning: %s: a write failed at t = %g s (%s): lines from here may "
                 "be missing until it can be written again (the series and checkpoints "
                 "report their own failures)\n",
                 (dir_ / "log.txt").c_str(), st_.time, std::strerror(errno));
  }
  log_.clear();
}

std::string RunLoop::describeFastest() const {
  const std::size_t i = fastestFluid<2>(p_);
  return i < p_.size() ? describeParticle<2>(p_, i, l0_, solver_->small().pnd0)
                       : std::string("no fluid particle");
}

RunSummary RunLoop::run() {
  g_signal.store(0);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  wall0_ = last_progress_ = steps_wall0_ = omp_get_wtime();
  last_checkpoint_wall_ = wall0_;
  t_begin_ = st_.time;
  steps_begin_ = st_.steps;
  tty_ = isatty(STDERR_FILENO) != 0;
  if (resumed_) checkpoint_time_ = st_.time;
  const double eps = 1e-9 * tc_.step;
  try {
    if (!resumed_ && settle()) {  // a stop while settling leaves the loop below unrun
      sample(0.0);
      if (tc_.snapshot_interval > 0) snapshot(0.0);
      // The settled state is the run's start: kept, so that a kill before the first scheduled
      // checkpoint does not lose the settling.
      if (settled_steps_ > 0 && (tc_.checkpoint_interval > 0 || tc_.checkpoint_wall_interval > 0))
        checkpoint("settled");
    }
    while (summary_.status == "completed" && st_.time < tc_.end - eps) {
      if (g_signal.load() != 0) {
        summary_.status = "interrupted";
        summary_.reason = "signal " + std::to_string(g_signal.load()) +
                          " at t = " + std::to_string(st_.time) + " s";
        checkpoint("signal");
        break;
      }
      if (!advance()) break;
    }
  } catch (const std::exception& e) {
    // Not the flow's failure but the machine's (a full disk, an unwritable file): the state
    // of the last checkpoint is whole, and a resume once the cause is fixed loses nothing.
    fail(std::string("error ") + (settling_ ? "while settling, " : "") +
         "at t = " + std::to_string(settling_ ? solver_->time() : st_.time) + " s: " + e.what() +
         (checkpoint_time_ >= 0.0
              ? "; the checkpoint at t = " + std::to_string(checkpoint_time_) +
                    " s is kept: once the cause is fixed (e.g. space freed), greenmps run "
                    "--resume continues from it"
              : "; no checkpoint was written yet: once the cause is fixed, greenmps run "
                "--overwrite starts it again"));
  }
  if (options_.progress && tty_) std::fprintf(stderr, "\n");
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  finish(omp_get_wtime() - wall0_);
  return summary_;
}

bool RunLoop::advance() {
  double dt = tc_.step;
  if (adapt_ && st_.last_speed > 0.0)
    dt = std::max(tc_.step_min, std::min(tc_.step, tc_.courant_max * l0_ / st_.last_speed));
  dt = std::min(dt, tc_.end - st_.time);
  keepStartPositions();
  const StepInfo info = solver_->step(p_, dt);
  ++st_.steps;
  double& t = st_.time;
  t = adapt_ ? t + dt : static_cast<double>(st_.steps) * tc_.step;
  if (!adapt_ && t > tc_.end) t = tc_.end;
  const double previous_speed = st_.last_speed;
  st_.last_speed = info.max_speed;
  st_.iteration_sum += info.ppe_iterations;

  if (config_.output.log_every_step)
    log_ << st_.steps << ' ' << t << ' ' << dt << ' ' << info.ppe_iterations << ' '
         << info.ppe_residual << ' ' << info.unknowns << ' ' << info.surface << ' '
         << info.max_speed << ' ' << info.courant << '\n';
  if (!guard(info, previous_speed)) return false;
  keepSchedule(dt);
  flushLog();
  const double now = omp_get_wtime();
  if (options_.progress && now - last_progress_ > (tty_ ? 0.5 : 10.0)) progress(now);
  return true;
}

bool RunLoop::guard(const StepInfo& info, double previous_speed) {
  const double t = st_.time;
  if (!info.ppe_converged)
    log_ << "# warning: t=" << t << " s step " << st_.steps << ": PPE did not converge in "
         << info.ppe_iterations << " iterations (relative residual " << info.ppe_residual << ")\n";
  if (!info.finite) {
    failNonFinite("at t = " + std::to_string(t) + " s (step " + std::to_string(st_.steps) + ")");
    return false;
  }
  if (tooManyPpeFailures(info,
                         "at t = " + std::to_string(t) + " s, step " + std::to_string(st_.steps)))
    return false;
  // A one-step jump of the largest speed is how a blow-up starts (a pair pressed together,
  // a pressure spike, a particle thrown): say which particle and its surroundings, while
  // the run may still recover or before the guards below stop it.
  if (previous_speed > 0.0 && info.max_speed > kSpeedJump * previous_speed &&
      info.courant > kJumpMinCourant && speed_jump_warnings_++ < 10)
    log_ << "# warning: t=" << t << " s step " << st_.steps << ": the largest speed jumped from "
         << previous_speed << " to " << info.max_speed << " m/s in one step: " << describeFastest()
         << "\n";
  if (info.courant > tc_.courant_max && !adapt_) {
    if (tc_.courant_action == "stop") {
      fail("Courant number " + std::to_string(info.courant) + " > " +
           std::to_string(tc_.courant_max) + " at t = " + std::to_string(t) +
           " s: " + describeFastest());
      return false;
    }
    if (st_.courant_warnings++ < 10)
      log_ << "# warning: t=" << t << " s: Courant number " << info.courant << " > "
           << tc_.courant_max << " (max speed " << info.max_speed << " m/s): " << describeFastest()
           << "\n";
  }
  return removeLeavers(t);
}

void RunLoop::failNonFinite(const std::string& at) {
  fail("non-finite position, velocity or pressure " + at + ": " +
       describeNonFinite<2>(p_, start_position_));
}

bool RunLoop::tooManyPpeFailures(const StepInfo& info, const std::string& last) {
  st_.ppe_failures = info.ppe_converged ? 0 : st_.ppe_failures + 1;
  if (info.ppe_converged || config_.method.ppe_max_failures <= 0 ||
      st_.ppe_failures < config_.method.ppe_max_failures)
    return false;
  fail("the PPE did not converge for " + std::to_string(st_.ppe_failures) +
       " consecutive steps (method.ppe_max_failures), last " + last + ", relative residual " +
       format("%.3g", info.ppe_residual));
  return true;
}

void RunLoop::keepStartPositions() {
  start_position_.resize(static_cast<std::size_t>(st_.initial_total));  // by id: the step
  for (std::size_t i = 0; i < p_.size(); ++i)                           // may reorder
    start_position_[static_cast<std::size_t>(p_.id[i])] = p_.position[i];
}

bool RunLoop::removeLeavers(double t) {
  const std::size_t removed = removeOutside(p_, lo_, hi_, t, log_);
  if (removed == 0) return true;
  // Indices moved: the solver's wall mirrors and lists must be rebuilt, exactly as a resumed
  // run rebuilds them from the compacted arrays.
  reinitialize(solver_->time(), p_.position);
  st_.removed_total += static_cast<std::int64_t>(removed);
  if (static_cast<double>(st_.removed_total) >
      config_.domain.max_outside_fraction * static_cast<double>(st_.initial_fluid)) {
    fail(std::to_string(st_.removed_total) +
         " fluid particles left the domain by t = " + std::to_string(t) +
         " s, more than domain.max_outside_fraction (ids and positions in log.txt)");
    return false;
  }
  return true;
}

// Nothing is sampled or checkpointed while settling: every file's time axis starts at the
// settled state, and a checkpoint must hold a time on that axis. A signal here stops the run
// with no state to resume (a study then runs the member again).
bool RunLoop::settle() {
  const long steps = config_.settleSteps();
  if (steps == 0) return true;
  const double dt = tc_.step;
  const double damping = std::exp(-dt / config_.settle.damping_time);
  const long damped = config_.settleDampedSteps();  // settle.free_time: the rest run free
  const double wall_start = omp_get_wtime();
  long unconverged = 0;
  settling_ = true;
  double last_settle_note = wall_start;
  for (long k = 1; k <= steps; ++k) {
    const double t = -static_cast<double>(steps - k) * dt;  // at the end of this step
    if (g_signal.load() != 0) {
      summary_.status = "interrupted";
      summary_.reason = "signal " + std::to_string(g_signal.load()) +
                        " while settling, at t = " + format("%.4g", t - dt) +
                        " s: the run had not started and left no checkpoint; run it again "
                        "(--overwrite)";
      return false;
    }
    keepStartPositions();
    const StepInfo info = solver_->step(p_, dt);
    settled_steps_ = k;
    if (k <= damped)
      parallelFor(p_.size(), [&](std::size_t i) {
        if (p_.kind[i] == Kind::fluid) p_.velocity[i] *= damping;
      });
    if (!info.finite) {
      failNonFinite("while settling, at t = " + format("%.4g", t) + " s");
      return false;
    }
    if (!info.ppe_converged) ++unconverged;
    if (tooManyPpeFailures(info, "at t = " + format("%.4g", t) + " s while settling") ||
        !removeLeavers(t))
      return false;
    const double now = omp_get_wtime();
    // log.txt has no step line before t = 0: a note every 10 s of wall time says how far the
    // settling is (a study's progress reads it, loggedTime), and the last is flushed.
    if (now - last_settle_note > 10.0) {
      last_settle_note = now;
      log_ << "# settling: t = " << t << " s, step " << k << " of " << steps << "\n";
      flushLog();
    }
    if (options_.progress && now - last_progress_ > (tty_ ? 0.5 : 10.0)) {
      last_progress_ = now;
      const double eta =
          static_cast<double>(steps - k) / static_cast<double>(k) * (now - wall_start);
      std::fprintf(stderr, "%ssettling: t = %.4f s (to 0)  ETA %s%s", tty_ ? "\r" : "", t,
                   formatDuration(eta).c_str(), tty_ ? "   " : "\n");
      std::fflush(stderr);
    }
  }
  solver_->setTime(0.0);
  settling_ = false;
  steps_wall0_ = omp_get_wtime();
  const std::size_t fastest = fastestFluid<2>(p_);
  const double speed = fastest < p_.size() ? p_.velocity[fastest].norm() : 0.0;
  // The run's first step follows the settled motion: "adapt" sizes it, and the speed-jump
  // guard compares it, with the speed left at t = 0 (as after any step of the run).
  st_.last_speed = speed;
  log_ << "# settled for " << config_.settleTime() << " s before t = 0 (" << steps
       << " steps, fluid velocities damped by exp(-dt/" << config_.settle.damping_time << " s) each"
       << (damped < steps ? " of the first " + std::to_string(damped) + " steps, the rest free"
                          : "")
       << ") in " << omp_get_wtime() - wall_start << " s wall: largest fluid speed at t = 0 "
       << speed << " m/s";
  if (unconverged > 0) log_ << "; the PPE did not converge in " << unconverged << " of the steps";
  log_ << "\n";
  flushLog();
  return true;
}

void RunLoop::keepSchedule(double dt) {
  const double t = st_.time;
  if (due(t, tc_.output_interval, dt, st_.next_sample)) sample(t);
  if (due(t, tc_.snapshot_interval, dt, st_.next_snapshot)) snapshot(t);
  const bool by_wall = tc_.checkpoint_wall_interval > 0 &&
                       omp_get_wtime() - last_checkpoint_wall_ >= tc_.checkpoint_wall_interval;
  const bool by_time = due(t, tc_.checkpoint_interval, dt, st_.next_checkpoint);
  if ((by_wall || by_time) && t < tc_.end - 1e-9 * tc_.step)
    checkpoint(tc_.checkpoint_interval > 0 ? "schedule" : "wall");
}

void RunLoop::progress(double now) {
  last_progress_ = now;
  const double t = st_.time;
  const double rate = static_cast<double>(st_.steps - steps_begin_) / (now - steps_wall0_);
  const double eta = (tc_.end - t) / (t - t_begin_) * (now - steps_wall0_);
  std::fprintf(stderr, "%st = %.4f / %.4f s  %6.1f steps/s  %.2f M particle-steps/s  ETA %s%s",
               tty_ ? "\r" : "", t, tc_.end, rate, rate * static_cast<double>(p_.size()) * 1e-6,
               formatDuration(eta).c_str(), tty_ ? "   " : "\n");
  std::fflush(stderr);
}

void RunLoop::finish(double wall) {
  if (summary_.status == "failed") {
    log_ << "# run failed: " << summary_.reason << "\n";
    try {
      if (config_.output.vtk) {
        // the state at the moment the run stopped (before t = 0 when it was settling)
        snapshot(settling_ ? solver_->time() : st_.time);
        log_ << "# snapshot of the failed state: vtk/particles_"
             << format("%06.0f", static_cast<double>(st_.snapshot_index - 1)) << ".vtu\n";
      } else {
        log_ << "# no snapshot of the failed state: output.vtk = false\n";
      }
    } catch (const std::exception& e) {
      log_ << "# the failure snapshot could not be written: " << e.what() << "\n";
    }
  } else if (summary_.status == "interrupted" && settling_) {
    log_ << "# run interrupted: " << summary_.reason << "\n";
  } else if (summary_.status == "interrupted") {
    log_ << "# run interrupted: " << summary_.reason
         << "; the state is in checkpoint/state.bin: continue with greenmps run --resume\n";
  } else {
    log_ << "# run completed\n";
  }
  const PhaseTimes& pt = solver_->phaseTimes();
  log_ << "# phases [s]: neighbours " << pt.neighbours << " predictor " << pt.predictor
       << " pnd+surface " << pt.pnd_surface << " assembly " << pt.assembly << " solve " << pt.solve
       << " correction " << pt.correction << "\n";
  log_ << "# neighbour lists built " << solver_->neighbours().builds() << " times in "
       << st_.steps - steps_begin_ + settled_steps_ << " steps"
       << (settled_steps_ > 0 ? " (" + std::to_string(settled_steps_) + " of them settling)" : "")
       << "\n";
  log_ << "# fluid particles removed outside the domain: " << st_.removed_total << "\n";
  flushLog();

  const auto steps_run = st_.steps - steps_begin_ + settled_steps_;  // settling's steps too
  summary_.steps = static_cast<long>(st_.steps);
  summary_.simulated_time = st_.time;
  summary_.wall_seconds = wall;
  summary_.particle_steps_per_second =
      wall > 0 ? static_cast<double>(steps_run) * static_cast<double>(st_.initial_total) / wall
               : 0.0;
  prov_.status = summary_.status;
  prov_.reason = summary_.reason;
  prov_.end_time = utcNow();
  prov_.wall_seconds = wall;
  prov_.steps = static_cast<long>(st_.steps);
  prov_.simulated_time = st_.time;
  prov_.particle_steps_per_second = summary_.particle_steps_per_second;
  prov_.mean_ppe_iterations =
      st_.steps > 0 ? st_.iteration_sum / static_cast<double>(st_.steps) : 0.0;
  try {
    writeProvenance(dir_ / "provenance.json", prov_);
  } catch (const std::exception& e) {
    log_ << "# provenance.json could not be written: " << e.what() << "\n";
    log_.flush();
    throw RunNotRecorded("the run ended " + summary_.status +
                             (summary_.reason.empty() ? " at t = " + std::to_string(st_.time) + " s"
                                                      : ": " + summary_.reason + ";") +
                             " provenance.json still says running: " + e.what() +
                             " (the series and log.txt are kept)",
                         summary_.status);
  }
}

}  // namespace

ParticleCounts countParticles(const Particles<2>& p) {
  ParticleCounts c;
  c.total = p.size();
  c.fluid = p.count(Kind::fluid);
  c.wall = p.count(Kind::wall);
  c.dummy = p.count(Kind::dummy);
  return c;
}

RunSummary runCase(const CaseConfig& config, const RunOptions& options) {
  return RunLoop(config, options).run();
}

}  // namespace greenmps
