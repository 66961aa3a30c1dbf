// The benchmark: C4 without protection at the paper's Δt, from t = 0, timed per phase.
#include "run/bench.hpp"

#include <omp.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "case/case_loader.hpp"
#include "case/geometry.hpp"
#include "mps/parallel.hpp"
#include "mps/solver.hpp"
#include "run/probes.hpp"
#include "version.hpp"

namespace greenmps {

double paperTimeStep(int resolution) {
  if (resolution <= 32) return 2.0e-4;
  if (resolution <= 64) return 1.0e-4;
  if (resolution <= 128) return 5.0e-5;
  return 2.0e-5;
}

namespace {

/// Peak resident memory of this process [bytes] (VmHWM), 0 if unknown.
double peakMemoryBytes() {
  std::ifstream in("/proc/self/status");
  std::string key;
  while (in >> key) {
    if (key == "VmHWM:") {
      double kb = 0;
      in >> kb;
      return kb * 1024.0;
    }
    std::getline(in, key);
  }
  return 0.0;
}

/// STREAM-style triad a = b + s c over arrays far larger than the caches; best of 5 [B/s].
double triadBandwidth() {
  const std::size_t n = std::size_t{1} << 23;  // 3 × 64 MiB
  std::vector<double> a(n), b(n, 1.0), c(n, 2.0);
  parallelFor(n, [&](std::size_t i) { a[i] = 0.0; });
  double best = 0.0;
  for (int rep = 0; rep < 5; ++rep) {
    const double t0 = omp_get_wtime();
    parallelFor(n, [&](std::size_t i) { a[i] = b[i] + 3.0 * c[i]; });
    const double t = omp_get_wtime() - t0;
    best = std::max(best, 3.0 * 8.0 * static_cast<double>(n) / t);
  }
  if (a[n / 2] != 7.0) std::fprintf(stderr, "bench: triad check failed\n");
  return best;
}

/// [first, last) of slice w of n values cut into `windows` near-equal consecutive slices.
std::pair<std::size_t, std::size_t> slice(std::size_t n, int w, int windows) {
  const auto parts = static_cast<std::size_t>(windows);
  return {n * static_cast<std::size_t>(w) / parts, n * static_cast<std::size_t>(w + 1) / parts};
}
}  // namespace

std::vector<double> windowMedians(const std::vector<double>& values, int windows) {
  std::vector<double> out;
  const std::size_t n = values.size();
  if (windows <= 0 || n < static_cast<std::size_t>(windows)) return out;
  for (int w = 0; w < windows; ++w) {
    const auto [lo, hi] = slice(n, w, windows);
    std::vector<double> part(values.begin() + static_cast<std::ptrdiff_t>(lo),
                             values.begin() + static_cast<std::ptrdiff_t>(hi));
    const std::size_t m = part.size() / 2;
    std::nth_element(part.begin(), part.begin() + static_cast<std::ptrdiff_t>(m), part.end());
    double median = part[m];
    if (part.size() % 2 == 0) {
      median = 0.5 * (median + *std::max_element(part.begin(),
                                                 part.begin() + static_cast<std::ptrdiff_t>(m)));
    }
    out.push_back(median);
  }
  return out;
}

namespace {

/// What the timed steps recorded: per step its wall time, CG iterations and whether the
/// lists were rebuilt; the totals; the bytes the solves streamed.
struct StepRecord {
  std::vector<double> seconds;
  std::vector<int> iterations;
  std::vector<int> rebuilds;
  long total_iterations = 0;
  int max_iterations = 0;
  double probe_seconds = 0.0;
  double solve_bytes = 0.0;
  double wall = 0.0;
  bool finite = true;
  int last_step = 0;  // the step that became non-finite, or the last one
};

/// Steps the case `steps` times from t = 0 at dt, sampling the probes at its output interval,
/// and records each step; stops at a non-finite step.
StepRecord timeSteps(const CaseConfig& config, Particles<2>& p, MpsSolver<2>& solver, double dt,
                     int steps) {
  std::vector<std::unique_ptr<Probe<2>>> probes;
  for (const auto& pc : config.probes) probes.push_back(createProbe<2>(pc, config));
  // At most every `steps + 1`: an interval longer than the timed steps samples none.
  const int sample_every = static_cast<int>(
      std::clamp(std::lround(config.time.output_interval / dt), 1L, static_cast<long>(steps) + 1L));
  StepRecord r;
  r.seconds.resize(static_cast<std::size_t>(steps));
  r.iterations.resize(r.seconds.size());
  r.rebuilds.resize(r.seconds.size());
  const double t0 = omp_get_wtime();
  for (int s = 1; s <= steps; ++s) {
    const auto k = static_cast<std::size_t>(s - 1);
    const double ts = omp_get_wtime();
    const StepInfo info = solver.step(p, dt);
    r.seconds[k] = omp_get_wtime() - ts;
    r.iterations[k] = info.ppe_iterations;
    r.rebuilds[k] = info.neighbours_rebuilt ? 1 : 0;
    r.total_iterations += info.ppe_iterations;
    r.max_iterations = std::max(r.max_iterations, info.ppe_iterations);
    // Bytes a Jacobi-PCG iteration streams: CSR (4-byte float value + 2-byte column offset,
    // or 4-byte column when wide, per off-diagonal entry, 4-byte row start, 8-byte diagonal)
    // and the vector passes (x, r, z, q, d, 1/diag: 19 doubles per row).
    const CsrMatrix& a = solver.lastMatrix();
    r.solve_bytes += static_cast<double>(info.ppe_iterations + 1) *
                     ((a.wide ? 8.0 : 6.0) * static_cast<double>(a.entries()) +
                      (4.0 + 8.0 + 19.0 * 8.0) * static_cast<double>(a.rows));
    if (s % sample_every == 0) {
      const double tp = omp_get_wtime();
      for (const auto& probe : probes) probe->sample(p);
      r.probe_seconds += omp_get_wtime() - tp;
    }
    r.last_step = s;
    if (!info.finite) {
      r.finite = false;
      break;
    }
  }
  r.wall = omp_get_wtime() - t0;
  return r;
}

/// The growth of the step time over the run: the median step time of each tenth of the steps
/// (medians: a noisy machine's outliers do not move them), and what the step does in each
/// tenth, CG iterations (mean) and list rebuilds. Empty with fewer than ten steps.
struct Tenths {
  static constexpr int kCount = 10;
  std::vector<double> median_seconds;
  std::vector<double> iterations;
  std::vector<long> rebuilds;
};

Tenths byTenth(const StepRecord& r) {
  Tenths t;
  t.median_seconds = windowMedians(r.seconds, Tenths::kCount);
  if (t.median_seconds.empty()) return t;
  for (int w = 0; w < Tenths::kCount; ++w) {
    const auto [lo, hi] = slice(r.seconds.size(), w, Tenths::kCount);
    long it = 0, rebuilds = 0;
    for (std::size_t k = lo; k < hi; ++k) {
      it += r.iterations[k];
      rebuilds += r.rebuilds[k];
    }
    t.iterations.push_back(static_cast<double>(it) / static_cast<double>(hi - lo));
    t.rebuilds.push_back(rebuilds);
  }
  return t;
}

struct PhaseRow {
  const char* name;
  double seconds;
};

/// What the benchmark reports: the case, the timings and the machine's bandwidth.
struct Summary {
  std::string case_name;  // [case] name: c4-none unless --case
  int resolution = 0, steps = 0, threads = 0;
  double dt = 0.0;
  std::size_t particles = 0, fluid = 0, list_entries = 0;
  double wall = 0.0, throughput = 0.0, memory = 0.0, bandwidth = 0.0, solve_bandwidth = 0.0;
  double mean_iterations = 0.0;
  int max_iterations = 0;
  bool wide_columns = false;
  std::vector<PhaseRow> phases;
  Tenths tenths;
};

void printSummary(const Summary& b) {
  std::printf("greenmps bench %s (%s): case %s, h1/l0 = %d, dt = %.3g s, %d steps, %d threads\n",
              kVersion, kGitCommit, b.case_name.c_str(), b.resolution, b.dt, b.steps, b.threads);
  std::printf("particles: %zu (fluid %zu)   neighbour-list entries %zu\n", b.particles, b.fluid,
              b.list_entries);
  double accounted = 0.0;
  for (const auto& row : b.phases) {
    std::printf("  %-32s %8.3f s  %5.1f %%\n", row.name, row.seconds, 100.0 * row.seconds / b.wall);
    accounted += row.seconds;
  }
  std::printf("  %-32s %8.3f s  %5.1f %%\n", "other", b.wall - accounted,
              100.0 * (b.wall - accounted) / b.wall);
  std::printf("CG iterations per step: mean %.1f, max %d; matrix columns as %s\n",
              b.mean_iterations, b.max_iterations,
              b.wide_columns ? "32-bit indices" : "16-bit offsets");
  std::printf("time per step: %.3f ms\n", 1e3 * b.wall / b.steps);
  const auto n = static_cast<double>(b.particles);
  std::printf("peak memory: %.0f MB, %.0f bytes per particle\n", b.memory / 1e6, b.memory / n);
  std::printf("solve bandwidth: %.2f GB/s; triad bandwidth %.2f GB/s; roofline ratio %.2f\n",
              b.solve_bandwidth / 1e9, b.bandwidth / 1e9, b.solve_bandwidth / b.bandwidth);
  const Tenths& t = b.tenths;
  if (!t.median_seconds.empty()) {
    std::printf("step time by tenth of the run (median, ms, %.3g s simulated):", b.steps * b.dt);
    for (double v : t.median_seconds) std::printf(" %.2f", 1e3 * v);
    std::printf("; last/first %.2f\n", t.median_seconds.back() / t.median_seconds.front());
    std::printf("  CG iterations (mean) and list rebuilds by tenth:");
    for (std::size_t k = 0; k < t.iterations.size(); ++k)
      std::printf(" %.1f/%ld", t.iterations[k], t.rebuilds[k]);
    std::printf("\n");
  }
  std::printf("throughput: %.0f particle-steps/s\n", b.throughput);
}

nlohmann::json toJson(const Summary& b) {
  nlohmann::json j;
  j["version"] = kVersion;
  j["git_commit"] = kGitCommit;
  j["case"] = b.case_name;
  j["resolution"] = b.resolution;
  j["dt"] = b.dt;
  j["steps"] = b.steps;
  j["threads"] = b.threads;
  j["particles"] = b.particles;
  j["wall_seconds"] = b.wall;
  j["seconds_per_step"] = b.wall / b.steps;
  j["throughput_particle_steps_per_second"] = b.throughput;
  j["cg_iterations_mean"] = b.mean_iterations;
  j["cg_iterations_max"] = b.max_iterations;
  j["peak_memory_bytes"] = b.memory;
  j["bytes_per_particle"] = b.memory / static_cast<double>(b.particles);
  j["triad_bandwidth"] = b.bandwidth;
  j["solve_bandwidth"] = b.solve_bandwidth;
  j["roofline_ratio"] = b.solve_bandwidth / b.bandwidth;
  j["ppe_columns_wide"] = b.wide_columns;
  for (const auto& row : b.phases) j["phases"][row.name] = row.seconds;
  const Tenths& t = b.tenths;
  if (!t.median_seconds.empty()) {
    j["step_seconds_median_by_tenth"] = t.median_seconds;
    j["step_time_growth"] = t.median_seconds.back() / t.median_seconds.front();
    j["cg_iterations_mean_by_tenth"] = t.iterations;
    j["neighbour_rebuilds_by_tenth"] = t.rebuilds;
  }
  return j;
}

}  // namespace

int runBench(const BenchOptions& o) {
  // The results file is opened before any compute, so a bad path costs nothing.
  std::ofstream json_out(o.json_path);
  if (!json_out) {
    std::fprintf(stderr,
                 "greenmps bench: cannot write --json %s: %s; give a file in an existing, "
                 "writable folder\n",
                 o.json_path.c_str(), std::strerror(errno));
    return 2;
  }
  setThreadCount(o.threads);
  const std::string file =
      o.case_file.empty()
          ? (std::filesystem::path(kSourceDir) / "cases" / "green-water" / "c4-none.toml").string()
          : o.case_file;
  // The benchmark sets the resolution of a [green_water] case; another case would get an empty
  // [green_water] from that override and a message about its missing keys instead.
  if (!loadCase(file, o.overrides).green_water) {
    std::fprintf(stderr,
                 "greenmps bench: %s has no [green_water] table: the benchmark sets its "
                 "resolution (green_water.resolution); give a green-water case "
                 "(cases/green-water/*.toml)\n",
                 file.c_str());
    return 2;
  }
  const double dt = paperTimeStep(o.resolution);
  char res[64], step[64];
  std::snprintf(res, sizeof(res), "green_water.resolution=%d", o.resolution);
  std::snprintf(step, sizeof(step), "time.step=%.17g", dt);
  std::vector<std::string> sets = {res, step};
  sets.insert(sets.end(), o.overrides.begin(), o.overrides.end());
  const CaseConfig config = loadCase(file, sets);

  Particles<2> p = buildParticles<2>(config);
  MpsSolver<2> solver(solverSetup<2>(config));
  solver.initialize(p);
  const StepRecord r = timeSteps(config, p, solver, dt, o.steps);
  if (!r.finite) {
    std::fprintf(stderr, "bench: the run became non-finite at step %d\n", r.last_step);
    return 3;
  }
  const PhaseTimes& pt = solver.phaseTimes();
  Summary b;
  b.case_name = config.name;
  b.resolution = o.resolution;
  b.steps = o.steps;
  b.threads = threadCount();
  b.dt = dt;
  b.particles = p.size();
  b.fluid = p.count(Kind::fluid);
  b.list_entries = solver.neighbours().entries();
  b.wall = r.wall;
  b.throughput = static_cast<double>(p.size()) * o.steps / r.wall;
  b.memory = peakMemoryBytes();  // before the triad's arrays
  b.bandwidth = triadBandwidth();
  b.solve_bandwidth = pt.solve > 0 ? r.solve_bytes / pt.solve : 0.0;
  b.mean_iterations = static_cast<double>(r.total_iterations) / o.steps;
  b.max_iterations = r.max_iterations;
  b.wide_columns = solver.lastMatrix().wide;
  b.phases = {{"neighbour search", pt.neighbours},
              {"predictor (viscosity, gravity)", pt.predictor},
              {"pnd and free surface", pt.pnd_surface},
              {"PPE assembly", pt.assembly},
              {"PPE solve", pt.solve},
              {"gradient and correction", pt.correction},
              {"probes", r.probe_seconds}};
  b.tenths = byTenth(r);
  printSummary(b);
  const nlohmann::json j = toJson(b);
  json_out << j.dump(2) << "\n";
  json_out.close();
  if (!json_out) {
    std::fprintf(stderr, "greenmps bench: writing %s failed\n", o.json_path.c_str());
    return 2;
  }
  return 0;
}

}  // namespace greenmps
