// `greenmps bench`: a fixed, documented workload timed per phase, with a roofline ratio
// against a triad bandwidth measured in the same run.
#pragma once

#include <string>
#include <vector>

namespace greenmps {

struct BenchOptions {
  int resolution = 64;    // h1/l0 of the C4 green-water case without protection
  int threads = 0;        // 0: OpenMP default
  int steps = 200;        // time steps from t = 0
  std::string case_file;  // default: <source>/cases/green-water/c4-none.toml
  std::string json_path = "bench.json";
  std::vector<std::string> overrides;  // extra --set KEY=VALUE, applied after the defaults
};

/// Runs the benchmark, prints the table and the last line "throughput: N particle-steps/s",
/// and writes the results to options.json_path. Returns 0 on success.
int runBench(const BenchOptions& options);

/// Median of each of `windows` consecutive, near-equal slices of `values` (empty when there
/// are fewer values than windows): the bench's step time by tenth of the run.
std::vector<double> windowMedians(const std::vector<double>& values, int windows);

/// The paper's time step for a resolution h1/l0 (Table 3; SPEC §5); between rows, the step
/// of the next finer row.
double paperTimeStep(int resolution);

}  // namespace greenmps
