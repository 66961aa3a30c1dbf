// Run loop: fixed or Courant-adapted Δt, sampling on an exact output schedule, VTU
// snapshots, per-step log, progress line, and guards that stop a run with a diagnosis.
#include "run.hpp"

#include <omp.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <vector>

#include "case_loader.hpp"
#include "geometry.hpp"
#include "output.hpp"
#include "parallel.hpp"
#include "probes.hpp"
#include "solver.hpp"

namespace greenmps {

namespace {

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
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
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
  namespace fs = std::filesystem;
  setThreadCount(options.threads);
  const fs::path dir = options.out_dir;
  fs::create_directories(dir / "series");
  fs::create_directories(dir / "vtk");
  fs::create_directories(dir / "checkpoint");
  {
    std::ofstream out(dir / "case.toml");
    out << caseToToml(config);
  }
  std::ofstream log(dir / "log.txt");
  log.setf(std::ios::scientific);
  log.precision(6);

  Particles<2> p = buildParticles(config);
  const ParticleCounts counts = countParticles(p);
  MpsSolver<2> solver(config);
  solver.initialize(p);

  Provenance prov;
  prov.status = "running";
  prov.case_file = config.source_file;
  prov.case_name = config.name;
  prov.command_line = options.command_line;
  prov.threads = threadCount();
  prov.host = hostName();
  prov.start_time = utcNow();
  prov.particles = counts.total;
  prov.fluid = counts.fluid;
  prov.wall = counts.wall;
  prov.dummy = counts.dummy;
  writeProvenance(dir / "provenance.json", prov);

  log << "# greenmps run of " << config.source_file << " (case " << config.name << ")\n"
      << "# particles: total=" << counts.total << " fluid=" << counts.fluid
      << " wall=" << counts.wall << " dummy=" << counts.dummy << "\n"
      << "# threads: " << prov.threads << "\n"
      << "# lattice: pnd0(small)=" << solver.small().pnd0 << " pnd0(large)=" << solver.large().pnd0
      << " lambda0(large)=" << solver.large().lambda0 << " m^2\n"
      << "# columns: step time[s] dt[s] ppe_iterations ppe_residual unknowns free_surface "
         "max_speed[m/s] courant\n";

  std::vector<std::unique_ptr<Probe<2>>> probes;
  std::vector<SeriesWriter> series;
  for (const auto& pc : config.probes) {
    probes.push_back(createProbe<2>(pc, config));
    series.emplace_back(dir / "series" / (pc.name + ".csv"), probes.back()->columns());
  }
  auto sample = [&](double t) {
    for (std::size_t k = 0; k < probes.size(); ++k) series[k].write(t, probes[k]->sample(p));
  };
  PvdIndex pvd(dir / "vtk" / "particles.pvd");
  long snapshot_index = 0;
  auto snapshot = [&](double t) {
    if (!config.output.vtk) return;
    char name[64];
    std::snprintf(name, sizeof(name), "particles_%06ld.vtu", snapshot_index++);
    writeVtu<2>(dir / "vtk" / name, p, t);
    pvd.add(t, name);
  };

  // Domain for the out-of-domain guard.
  Vec<2> lo, hi;
  if (config.domain.has_bounds) {
    lo = Vec<2>(config.domain.min[0], config.domain.min[1]);
    hi = Vec<2>(config.domain.max[0], config.domain.max[1]);
  } else {
    lo = Vec<2>::Constant(1e300);
    hi = Vec<2>::Constant(-1e300);
    for (const auto& x : p.position) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    const double margin = 0.5 * (hi - lo).maxCoeff();
    lo.array() -= margin;
    hi.array() += margin;
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  const TimeConfig& tc = config.time;
  const double l0 = config.particles.spacing;
  const bool adapt = tc.courant_action == "adapt";
  double t = 0.0;
  long steps = 0;
  long next_sample = 1;
  long next_snapshot = 1;
  double last_speed = 0.0;
  std::size_t removed_total = 0;
  long courant_warnings = 0;
  double iteration_sum = 0.0;
  RunSummary summary;
  summary.particles = counts.total;
  summary.status = "completed";

  sample(0.0);
  if (tc.snapshot_interval > 0) snapshot(0.0);

  const double wall0 = omp_get_wtime();
  double last_progress = wall0;
  const bool tty = isatty(STDERR_FILENO) != 0;
  const double eps = 1e-9 * tc.step;
  while (t < tc.end - eps) {
    if (g_signal.load() != 0) {
      summary.status = "interrupted";
      summary.reason =
          "signal " + std::to_string(g_signal.load()) + " at t = " + std::to_string(t) + " s";
      break;
    }
    double dt = tc.step;
    if (adapt && last_speed > 0.0)
      dt = std::max(tc.step_min, std::min(tc.step, tc.courant_max * l0 / last_speed));
    dt = std::min(dt, tc.end - t);
    const StepInfo info = solver.step(p, dt);
    ++steps;
    t = adapt ? t + dt : static_cast<double>(steps) * tc.step;
    if (!adapt && t > tc.end) t = tc.end;
    last_speed = info.max_speed;
    iteration_sum += info.ppe_iterations;

    if (config.output.log_every_step)
      log << steps << ' ' << t << ' ' << dt << ' ' << info.ppe_iterations << ' '
          << info.ppe_residual << ' ' << info.unknowns << ' ' << info.surface << ' '
          << info.max_speed << ' ' << info.courant << '\n';
    if (!info.ppe_converged)
      log << "# warning: t=" << t << " s step " << steps << ": PPE did not converge in "
          << info.ppe_iterations << " iterations (relative residual " << info.ppe_residual << ")\n";
    if (!info.finite) {
      summary.status = "failed";
      summary.reason = "non-finite position, velocity or pressure at t = " + std::to_string(t) +
                       " s (step " + std::to_string(steps) + ")";
      break;
    }
    if (info.courant > tc.courant_max && !adapt) {
      if (tc.courant_action == "stop") {
        summary.status = "failed";
        summary.reason = "Courant number " + std::to_string(info.courant) + " > " +
                         std::to_string(tc.courant_max) + " at t = " + std::to_string(t) + " s";
        break;
      }
      if (courant_warnings++ < 10)
        log << "# warning: t=" << t << " s: Courant number " << info.courant << " > "
            << tc.courant_max << " (max speed " << info.max_speed << " m/s)\n";
    }
    const std::size_t removed = removeOutside(p, lo, hi, t, log);
    removed_total += removed;
    if (removed > 0 && static_cast<double>(removed_total) >
                           config.domain.max_outside_fraction * static_cast<double>(counts.fluid)) {
      summary.status = "failed";
      summary.reason = std::to_string(removed_total) +
                       " fluid particles left the domain, more than domain.max_outside_fraction";
      break;
    }

    const double out_dt = tc.output_interval;
    if (t >= static_cast<double>(next_sample) * out_dt - 0.5 * dt) {
      sample(t);
      while (static_cast<double>(next_sample) * out_dt - 0.5 * dt <= t) ++next_sample;
    }
    if (tc.snapshot_interval > 0 &&
        t >= static_cast<double>(next_snapshot) * tc.snapshot_interval - 0.5 * dt) {
      snapshot(t);
      while (static_cast<double>(next_snapshot) * tc.snapshot_interval - 0.5 * dt <= t)
        ++next_snapshot;
    }

    const double now = omp_get_wtime();
    if (options.progress && now - last_progress > (tty ? 0.5 : 10.0)) {
      last_progress = now;
      const double rate = static_cast<double>(steps) / (now - wall0);
      const double eta = (tc.end - t) / t * (now - wall0);
      std::fprintf(stderr, "%st = %.4f / %.4f s  %6.1f steps/s  %.2f M particle-steps/s  ETA %s%s",
                   tty ? "\r" : "", t, tc.end, rate, rate * static_cast<double>(p.size()) * 1e-6,
                   formatDuration(eta).c_str(), tty ? "   " : "\n");
      std::fflush(stderr);
    }
  }
  if (options.progress && tty) std::fprintf(stderr, "\n");
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);

  const double wall = omp_get_wtime() - wall0;
  if (summary.status != "completed") {
    log << "# run " << summary.status << ": " << summary.reason << "\n";
    snapshot(t);  // the state at the moment the run stopped
  } else {
    log << "# run completed\n";
  }
  const PhaseTimes& pt = solver.phaseTimes();
  log << "# phases [s]: neighbours " << pt.neighbours << " predictor " << pt.predictor
      << " pnd+surface " << pt.pnd_surface << " assembly " << pt.assembly << " solve " << pt.solve
      << " correction " << pt.correction << "\n";
  log << "# fluid particles removed outside the domain: " << removed_total << "\n";

  summary.steps = steps;
  summary.simulated_time = t;
  summary.wall_seconds = wall;
  summary.particle_steps_per_second =
      wall > 0 ? static_cast<double>(steps) * static_cast<double>(counts.total) / wall : 0.0;
  prov.status = summary.status;
  prov.reason = summary.reason;
  prov.end_time = utcNow();
  prov.wall_seconds = wall;
  prov.steps = steps;
  prov.simulated_time = t;
  prov.particle_steps_per_second = summary.particle_steps_per_second;
  prov.mean_ppe_iterations = steps > 0 ? iteration_sum / static_cast<double>(steps) : 0.0;
  writeProvenance(dir / "provenance.json", prov);
  return summary;
}

}  // namespace greenmps
