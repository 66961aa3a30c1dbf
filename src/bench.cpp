// The benchmark: C4 without protection at the paper's Δt, from t = 0, timed per phase.
#include "bench.hpp"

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

#include "case_loader.hpp"
#include "geometry.hpp"
#include "parallel.hpp"
#include "probes.hpp"
#include "solver.hpp"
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
  const double dt = paperTimeStep(o.resolution);
  char res[64], step[64];
  std::snprintf(res, sizeof(res), "green_water.resolution=%d", o.resolution);
  std::snprintf(step, sizeof(step), "time.step=%.17g", dt);
  std::vector<std::string> sets = {res, step};
  sets.insert(sets.end(), o.overrides.begin(), o.overrides.end());
  const CaseConfig config = loadCase(file, sets);

  Particles<2> p = buildParticles(config);
  MpsSolver<2> solver(config);
  solver.initialize(p);
  std::vector<std::unique_ptr<Probe<2>>> probes;
  for (const auto& pc : config.probes) probes.push_back(createProbe<2>(pc, config));

  long iterations = 0;
  int max_iterations = 0;
  double probe_time = 0.0;
  double solve_bytes = 0.0;
  const int sample_every =
      std::max(1, static_cast<int>(std::lround(config.time.output_interval / dt)));
  std::vector<double> step_seconds(static_cast<std::size_t>(o.steps));
  std::vector<int> step_iterations(step_seconds.size()), step_rebuilds(step_seconds.size());
  const double t0 = omp_get_wtime();
  for (int s = 1; s <= o.steps; ++s) {
    const double ts = omp_get_wtime();
    const StepInfo info = solver.step(p, dt);
    step_seconds[static_cast<std::size_t>(s - 1)] = omp_get_wtime() - ts;
    step_iterations[static_cast<std::size_t>(s - 1)] = info.ppe_iterations;
    step_rebuilds[static_cast<std::size_t>(s - 1)] = info.neighbours_rebuilt ? 1 : 0;
    iterations += info.ppe_iterations;
    max_iterations = std::max(max_iterations, info.ppe_iterations);
    // Bytes a Jacobi-PCG iteration streams: CSR (4-byte float value + 2-byte column offset,
    // or 4-byte column when wide, per off-diagonal entry, 4-byte row start, 8-byte diagonal)
    // and the vector passes (x, r, z, q, d, 1/diag: 19 doubles per row).
    const CsrMatrix& a = solver.lastMatrix();
    solve_bytes += static_cast<double>(info.ppe_iterations + 1) *
                   ((a.wide ? 8.0 : 6.0) * static_cast<double>(a.entries()) +
                    (4.0 + 8.0 + 19.0 * 8.0) * static_cast<double>(a.rows));
    if (s % sample_every == 0) {
      const double tp = omp_get_wtime();
      for (const auto& probe : probes) probe->sample(p);
      probe_time += omp_get_wtime() - tp;
    }
    if (!info.finite) {
      std::fprintf(stderr, "bench: the run became non-finite at step %d\n", s);
      return 3;
    }
  }
  const double wall = omp_get_wtime() - t0;
  const PhaseTimes& pt = solver.phaseTimes();
  const double n = static_cast<double>(p.size());
  const double throughput = n * o.steps / wall;
  const double memory = peakMemoryBytes();  // before the triad's arrays
  const double bandwidth = triadBandwidth();
  const double solve_bandwidth = pt.solve > 0 ? solve_bytes / pt.solve : 0.0;

  std::printf(
      "greenmps bench %s (%s): C4 without protection, h1/l0 = %d, dt = %.3g s, %d steps, "
      "%d threads\n",
      kVersion, kGitCommit, o.resolution, dt, o.steps, threadCount());
  std::printf("particles: %zu (fluid %zu)   neighbour-list entries %zu\n", p.size(),
              p.count(Kind::fluid), solver.neighbours().entries());
  struct Row {
    const char* name;
    double seconds;
  };
  const Row rows[] = {{"neighbour search", pt.neighbours},
                      {"predictor (viscosity, gravity)", pt.predictor},
                      {"pnd and free surface", pt.pnd_surface},
                      {"PPE assembly", pt.assembly},
                      {"PPE solve", pt.solve},
                      {"gradient and correction", pt.correction},
                      {"probes", probe_time}};
  double accounted = 0.0;
  for (const auto& r : rows) {
    std::printf("  %-32s %8.3f s  %5.1f %%\n", r.name, r.seconds, 100.0 * r.seconds / wall);
    accounted += r.seconds;
  }
  std::printf("  %-32s %8.3f s  %5.1f %%\n", "other", wall - accounted,
              100.0 * (wall - accounted) / wall);
  std::printf("CG iterations per step: mean %.1f, max %d; matrix columns as %s\n",
              static_cast<double>(iterations) / o.steps, max_iterations,
              solver.lastMatrix().wide ? "32-bit indices" : "16-bit offsets");
  std::printf("time per step: %.3f ms\n", 1e3 * wall / o.steps);
  std::printf("peak memory: %.0f MB, %.0f bytes per particle\n", memory / 1e6, memory / n);
  std::printf("solve bandwidth: %.2f GB/s; triad bandwidth %.2f GB/s; roofline ratio %.2f\n",
              solve_bandwidth / 1e9, bandwidth / 1e9, solve_bandwidth / bandwidth);
  // Growth of the step time over the run: the median step time of each tenth of the steps
  // (medians: a noisy machine's outliers do not move them), and the last tenth's over the
  // first's. Over a 2 s run this says whether the step gets dearer as the flow develops.
  constexpr int kTenths = 10;
  const std::vector<double> tenths = windowMedians(step_seconds, kTenths);
  std::vector<double> tenth_iterations;
  std::vector<long> tenth_rebuilds;
  if (!tenths.empty()) {
    std::printf("step time by tenth of the run (median, ms, %.3g s simulated):", o.steps * dt);
    for (double t : tenths) std::printf(" %.2f", 1e3 * t);
    std::printf("; last/first %.2f\n", tenths.back() / tenths.front());
    // What the step does in each tenth: CG iterations (mean) and neighbour-list rebuilds.
    std::printf("  CG iterations (mean) and list rebuilds by tenth:");
    for (int w = 0; w < kTenths; ++w) {
      const auto [lo, hi] = slice(step_seconds.size(), w, kTenths);
      long it = 0, rebuilds = 0;
      for (std::size_t k = lo; k < hi; ++k) {
        it += step_iterations[k];
        rebuilds += step_rebuilds[k];
      }
      std::printf(" %.1f/%ld", static_cast<double>(it) / static_cast<double>(hi - lo), rebuilds);
      tenth_iterations.push_back(static_cast<double>(it) / static_cast<double>(hi - lo));
      tenth_rebuilds.push_back(rebuilds);
    }
    std::printf("\n");
  }
  std::printf("throughput: %.0f particle-steps/s\n", throughput);

  nlohmann::json j;
  j["version"] = kVersion;
  j["git_commit"] = kGitCommit;
  j["resolution"] = o.resolution;
  j["dt"] = dt;
  j["steps"] = o.steps;
  j["threads"] = threadCount();
  j["particles"] = p.size();
  j["wall_seconds"] = wall;
  j["seconds_per_step"] = wall / o.steps;
  j["throughput_particle_steps_per_second"] = throughput;
  j["cg_iterations_mean"] = static_cast<double>(iterations) / o.steps;
  j["cg_iterations_max"] = max_iterations;
  j["peak_memory_bytes"] = memory;
  j["bytes_per_particle"] = memory / n;
  j["triad_bandwidth"] = bandwidth;
  j["solve_bandwidth"] = solve_bandwidth;
  j["roofline_ratio"] = solve_bandwidth / bandwidth;
  j["ppe_columns_wide"] = solver.lastMatrix().wide;
  for (const auto& r : rows) j["phases"][r.name] = r.seconds;
  if (!tenths.empty()) {
    j["step_seconds_median_by_tenth"] = tenths;
    j["step_time_growth"] = tenths.back() / tenths.front();
    j["cg_iterations_mean_by_tenth"] = tenth_iterations;
    j["neighbour_rebuilds_by_tenth"] = tenth_rebuilds;
  }
  json_out << j.dump(2) << "\n";
  json_out.close();
  if (!json_out) {
    std::fprintf(stderr, "greenmps bench: writing %s failed\n", o.json_path.c_str());
    return 2;
  }
  return 0;
}

}  // namespace greenmps
