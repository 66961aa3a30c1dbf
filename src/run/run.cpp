// Run loop: fixed or Courant-adapted Δt, sampling on an exact output schedule, VTU
// snapshots, checkpoints and --resume, per-step log, progress line (the guards and the
// settling: src/run/run_guards.cpp).
#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <limits>

#include "case/case_loader.hpp"
#include "case/case_writer.hpp"
#include "case/geometry.hpp"
#include "mps/parallel.hpp"
#include "run/atomic_file.hpp"
#include "run/diagnose.hpp"
#include "run/resume.hpp"
#include "run/run_loop.hpp"

namespace greenmps {

namespace run_detail {

std::atomic<int> g_signal{0};

std::string formatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--:--";
  const long s = std::lround(seconds);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

std::string format(const char* fmt, double a, double b) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

namespace {

extern "C" void onSignal(int sig) {
  g_signal.store(sig);
}

std::string hostName() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

/// Whether `t` has reached the next multiple of `interval` counted by `next` (within half a
/// step), advancing `next` past t when it has.
bool due(double t, double interval, double dt, std::int64_t& next) {
  if (interval <= 0 || t < static_cast<double>(next) * interval - 0.5 * dt) return false;
  while (static_cast<double>(next) * interval - 0.5 * dt <= t) ++next;
  return true;
}

}  // namespace

template <int Dim>
RunLoop<Dim>::RunLoop(const CaseConfig& config, const RunOptions& options)
    : lock_(options.out_dir, kRunFolderLock, "run",
            "wait for it to end, or give this run another --out"),
      config_(config),
      options_(options),
      tc_(config.time),
      dir_(options.out_dir),
      l0_(config.particles.spacing),
      adapt_(config.time.courant_action == "adapt"),
      stop_on_courant_(config.time.courant_action == "stop") {
  setThreadCount(options.threads);
  // Everything that can refuse a run or a resume is checked before a file is touched: the
  // particles are built (and the probes checked against them) before an earlier run in the
  // folder is cleared.
  if (options.resume) {
    resumed_ = checkpointToResume<Dim>(dir_, config, &resume_note_);
    if (!resume_note_.empty())
      std::fprintf(stderr, "greenmps: warning: %s\n", resume_note_.c_str());
  } else {
    p_ = buildParticles<Dim>(config_);
    const auto guard = guardBox(config_, p_);
    st_.domain_lo = guard.min;
    st_.domain_hi = guard.max;
    checkProbesCanMeasure(config_, p_, guard);
    refuseOrClearEarlierRun(dir_, options.overwrite);
  }
  openFolder();
  buildOrRestore();
  writeHeader();
  openSeries();
  // The guard box is kept as the case's 2D points (RunState; 3D: issue 44).
  static_assert(Dim == 2, "RunState's domain box is 2D");
  lo_ = Vec<Dim>(st_.domain_lo[0], st_.domain_lo[1]);
  hi_ = Vec<Dim>(st_.domain_hi[0], st_.domain_hi[1]);
  summary_.particles = static_cast<std::size_t>(st_.initial_total);
  summary_.status = "completed";
}

template <int Dim>
void RunLoop<Dim>::openFolder() {
  fs::create_directories(dir_ / "series");
  fs::create_directories(dir_ / "vtk");
  fs::create_directories(dir_ / "checkpoint");
  writeTextFile(dir_ / "case.toml", caseToToml(config_));
  log_.open(dir_ / "log.txt", resumed_ ? std::ios::app : std::ios::trunc);
  log_.setf(std::ios::scientific);
  log_.precision(6);
}

template <int Dim>
void RunLoop<Dim>::buildOrRestore() {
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
  solver_.emplace(solverSetup<Dim>(config_));
  if (resumed_)
    reinitialize(st_.solver_time, resumed_->list_origin, &resumed_->coarse);
  else  // a settling run starts before t = 0 (settle())
    solver_->initialize(p_, -config_.settleTime());
}

// restore() recomputes pnd and the free-surface flags; keep the checkpoint's (and, after a
// removal, the step's) so that the state is exactly the uninterrupted run's.
template <int Dim>
void RunLoop<Dim>::reinitialize(double solver_time, const std::vector<Vec<Dim>>& list_origin,
                                const CoarseOperatorState* coarse) {
  const std::vector<double> pnd = p_.pnd;
  const std::vector<std::uint8_t> surface = p_.surface;
  solver_->restore(p_, solver_time, list_origin, coarse);
  p_.pnd = pnd;
  p_.surface = surface;
}

template <int Dim>
void RunLoop<Dim>::writeHeader() {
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
            "max_speed[m/s] courant fastest_x[m] fastest_y[m]\n";
  }
  flushLog();
}

template <int Dim>
void RunLoop<Dim>::openSeries() {
  for (const auto& pc : config_.probes) {
    probes_.push_back(createProbe<Dim>(pc, config_));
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

template <int Dim>
void RunLoop<Dim>::sample(double t) {
  for (std::size_t k = 0; k < probes_.size(); ++k) series_[k].write(t, probes_[k]->sample(p_));
  ++st_.samples;
}

template <int Dim>
void RunLoop<Dim>::snapshot(double t) {
  if (!config_.output.vtk) return;
  char name[64];
  std::snprintf(name, sizeof(name), "particles_%06ld.vtu", static_cast<long>(st_.snapshot_index++));
  writeVtu<Dim>(dir_ / "vtk" / name, p_, t);
  pvd_->add(t, name);
}

template <int Dim>
void RunLoop<Dim>::checkpoint(const char* why) {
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

template <int Dim>
void RunLoop<Dim>::flushLog() {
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

template <int Dim>
std::string RunLoop<Dim>::describeFastest() const {
  const std::size_t i = fastestFluid<Dim>(p_);
  return i < p_.size() ? describeParticle<Dim>(p_, i, l0_, solver_->small().pnd0)
                       : std::string("no fluid particle");
}

template <int Dim>
RunSummary RunLoop<Dim>::run() {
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

template <int Dim>
bool RunLoop<Dim>::advance() {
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

  if (config_.output.log_every_step) {
    // Where the largest speed is: a still-water run's motion or a blow-up's start is then
    // found in the log, not only in the snapshots (one more pass over the particles).
    const std::size_t fastest = fastestFluid<Dim>(p_);
    const Vec<Dim> at = fastest < p_.size()
                            ? p_.position[fastest]
                            : Vec<Dim>::Constant(std::numeric_limits<double>::quiet_NaN());
    log_ << st_.steps << ' ' << t << ' ' << dt << ' ' << info.ppe_iterations << ' '
         << info.ppe_residual << ' ' << info.unknowns << ' ' << info.surface << ' '
         << info.max_speed << ' ' << info.courant << ' ' << at[0] << ' ' << at[1] << '\n';
  }
  if (!guard(info, previous_speed)) return false;
  keepSchedule(dt);
  flushLog();
  const double now = omp_get_wtime();
  if (options_.progress && now - last_progress_ > (tty_ ? 0.5 : 10.0)) progress(now);
  return true;
}

template <int Dim>
void RunLoop<Dim>::keepSchedule(double dt) {
  const double t = st_.time;
  if (due(t, tc_.output_interval, dt, st_.next_sample)) sample(t);
  if (due(t, tc_.snapshot_interval, dt, st_.next_snapshot)) snapshot(t);
  const bool by_wall = tc_.checkpoint_wall_interval > 0 &&
                       omp_get_wtime() - last_checkpoint_wall_ >= tc_.checkpoint_wall_interval;
  const bool by_time = due(t, tc_.checkpoint_interval, dt, st_.next_checkpoint);
  if ((by_wall || by_time) && t < tc_.end - 1e-9 * tc_.step)
    checkpoint(tc_.checkpoint_interval > 0 ? "schedule" : "wall");
}

template <int Dim>
void RunLoop<Dim>::progress(double now) {
  last_progress_ = now;
  const double t = st_.time;
  const double rate = static_cast<double>(st_.steps - steps_begin_) / (now - steps_wall0_);
  const double eta = (tc_.end - t) / (t - t_begin_) * (now - steps_wall0_);
  std::fprintf(stderr, "%st = %.4f / %.4f s  %6.1f steps/s  %.2f M particle-steps/s  ETA %s%s",
               tty_ ? "\r" : "", t, tc_.end, rate, rate * static_cast<double>(p_.size()) * 1e-6,
               formatDuration(eta).c_str(), tty_ ? "   " : "\n");
  std::fflush(stderr);
}

template <int Dim>
void RunLoop<Dim>::warnSilentProbes() {
  const std::string file = config_.sourceName();
  for (const ProbeConfig& c : config_.probes) {
    SeriesReadback r;
    try {
      r = readBackSeries(dir_ / "series" / (c.name + ".csv"));
    } catch (const std::exception& e) {
      log_ << "# the series of probe \"" << c.name << "\" could not be read back: " << e.what()
           << "\n";
      continue;
    }
    // One row is t = 0 alone, where a probe the water has yet to reach reads 0 by right.
    if (r.rows < 2 || !r.all_zero) continue;
    std::string w = file + ":" + std::to_string(c.line) + ": probe \"" + c.name +
                    "\" read 0 in all " + std::to_string(r.rows) +
                    " samples to t = " + format("%.4g", r.last_time) + " s: " + silentProbeHint(c) +
                    "; if the water was meant to reach it by then, move it";
    log_ << "# warning: " << w << "\n";
    summary_.warnings.push_back(std::move(w));
  }
}

template <int Dim>
void RunLoop<Dim>::finish(double wall) {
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
  warnSilentProbes();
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

template class RunLoop<2>;

}  // namespace run_detail

template <int Dim>
ParticleCounts countParticles(const Particles<Dim>& p) {
  ParticleCounts c;
  c.total = p.size();
  c.fluid = p.count(Kind::fluid);
  c.wall = p.count(Kind::wall);
  c.dummy = p.count(Kind::dummy);
  return c;
}
template ParticleCounts countParticles<2>(const Particles<2>&);
template ParticleCounts countParticles<3>(const Particles<3>&);

RunSummary runCase(const CaseConfig& config, const RunOptions& options) {
  // 2D: the only dimension the case format has (3D: issue 44).
  return run_detail::RunLoop<2>(config, options).run();
}

}  // namespace greenmps
