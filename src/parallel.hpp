// The one place that owns the OpenMP pragmas: a parallel loop and a deterministic sum.
// Kernels gather from neighbours and write only to their own index, so every result is
// independent of the thread count (no atomics, no order-dependent reductions).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace greenmps {

/// Calls f(i) for i in [0, n), split statically over the OpenMP threads.
template <class F>
void parallelFor(std::size_t n, F&& f) {
  const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static)
  for (long i = 0; i < count; ++i) f(static_cast<std::size_t>(i));
}

/// Calls f(begin, end) -> std::array<double, K> for fixed blocks [begin, end) of [0, n) in
/// parallel; f returns the block's partial sums (kept in registers: writing them into the
/// shared array row by row would false-share cache lines between threads). Returns the K
/// totals, summed over blocks in order: a loop and its reductions fused in one pass, still
/// independent of the thread count.
template <int K, class F>
std::array<double, K> blockedSums(std::size_t n, F&& f) {
  constexpr std::size_t kBlock = 2048;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  thread_local std::vector<std::array<double, K>> partial;
  partial.assign(blocks, std::array<double, K>{});
  auto* out = partial.data();
  parallelFor(blocks, [&](std::size_t b) {
    const std::size_t end = (b + 1) * kBlock < n ? (b + 1) * kBlock : n;
    out[b] = f(b * kBlock, end);
  });
  std::array<double, K> total{};
  for (std::size_t b = 0; b < blocks; ++b)
    for (int k = 0; k < K; ++k) total[k] += partial[b][k];
  return total;
}

/// Σ_{i<n} f(i), summed in fixed blocks and then over blocks in order, so the rounding
/// does not depend on how many threads ran.
template <class F>
double deterministicSum(std::size_t n, F&& f) {
  return blockedSums<1>(n, [&](std::size_t lo, std::size_t hi) {
    double s = 0.0;
    for (std::size_t i = lo; i < hi; ++i) s += f(i);
    return std::array<double, 1>{s};
  })[0];
}

/// max_{i<n} f(i) (exact, hence thread-count independent); `init` for n = 0.
template <class F>
double parallelMax(std::size_t n, double init, F&& f) {
  double m = init;
  const long count = static_cast<long>(n);
#pragma omp parallel for schedule(static) reduction(max : m)
  for (long i = 0; i < count; ++i) {
    const double v = f(static_cast<std::size_t>(i));
    if (v > m) m = v;
  }
  return m;
}

/// Sets the number of OpenMP threads used by every parallel loop; 0 keeps the default.
void setThreadCount(int threads);
/// Threads the parallel loops will use.
int threadCount();

}  // namespace greenmps
