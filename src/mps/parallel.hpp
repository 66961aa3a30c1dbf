// The one place that owns the OpenMP pragmas: a parallel loop and a deterministic sum.
// Kernels gather from neighbours and write only to their own index, so every result is
// independent of the thread count (no atomics, no order-dependent reductions).
#pragma once

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

namespace greenmps {

namespace detail {

/// The split of one parallel loop over the threads, balanced by their measured speed. On a
/// shared 2-core virtual machine the thread on the core that takes the host's interrupts
/// runs every kernel 1.3–1.6 times slower than the other (perf, docs/performance.md), and
/// an even static split waits for it. Each loop (each call site: one instance per lambda
/// type) keeps one weight per thread, the share of the items it gets, moved towards the
/// shares that would have made the last run's threads finish together. Which thread does
/// which item never changes a result: every loop writes only its own items, and the sums
/// are over fixed blocks (blockedSums), so the results stay independent of the split.
struct LoopBalance {
  static constexpr int kMaxThreads = 64;
  int threads = 0;
  std::array<double, kMaxThreads> weight{};

  /// Item bounds of the T threads for n items: thread t runs [bound[t], bound[t + 1]).
  void split(std::size_t n, int team, std::array<std::size_t, kMaxThreads + 1>& bound) {
    if (threads != team) {
      threads = team;
      weight.fill(0.0);
      for (int t = 0; t < team; ++t) weight[t] = 1.0 / team;
    }
    double cumulative = 0.0;
    bound[0] = 0;
    for (int t = 0; t < team; ++t) {
      cumulative += weight[t];
      bound[t + 1] = t + 1 == team ? n
                                   : std::min(n, static_cast<std::size_t>(std::llround(
                                                     cumulative * static_cast<double>(n))));
    }
  }
  /// Moves the weights halfway towards the measured speeds (items per second) of the run.
  void learn(const std::array<std::size_t, kMaxThreads + 1>& bound,
             const std::array<double, kMaxThreads>& seconds) {
    std::array<double, kMaxThreads> speed{};
    double total = 0.0;
    for (int t = 0; t < threads; ++t) {
      const double items = static_cast<double>(bound[t + 1] - bound[t]);
      if (items < 1.0 || !(seconds[t] > 2e-5)) return;  // too short to measure
      speed[t] = items / seconds[t];
      total += speed[t];
    }
    // No thread is starved by one noisy run: at least 0.25 / T before the normalisation
    // (whose sum is at most 1.25), so at least a fifth of an even share after it.
    const double floor = 0.25 / threads;
    double sum = 0.0;
    for (int t = 0; t < threads; ++t) {
      weight[t] = std::max(floor, 0.5 * weight[t] + 0.5 * speed[t] / total);
      sum += weight[t];
    }
    for (int t = 0; t < threads; ++t) weight[t] /= sum;
  }
};

/// Runs body(t, begin, end) on every thread t of a team for its share of [0, n), balanced
/// by `balance`; small loops are split evenly and not measured.
template <class Body>
void balancedRanges(LoopBalance& balance, std::size_t n, Body&& body,
                    std::size_t measured_from = 4096) {
  const int team = omp_get_max_threads();
  if (team <= 1) {
    body(0, std::size_t{0}, n);
    return;
  }
  // More threads than weights: an even split, as for a smaller team than asked.
  const bool weighted = team <= LoopBalance::kMaxThreads;
  std::array<std::size_t, LoopBalance::kMaxThreads + 1> bound{};
  std::array<double, LoopBalance::kMaxThreads> seconds{};
  const bool measured = weighted && n >= measured_from;
  if (measured) {
    balance.split(n, team, bound);
  } else if (weighted) {
    for (int t = 0; t <= team; ++t) bound[t] = n * static_cast<std::size_t>(t) / team;
  }
  bool whole_team = true;
#pragma omp parallel num_threads(team)
  {
    const int t = omp_get_thread_num();
    if (!weighted || omp_get_num_threads() != team) {  // even split over the actual team
      const auto size = static_cast<std::size_t>(omp_get_num_threads());
      const auto k = static_cast<std::size_t>(t);
#pragma omp single nowait
      whole_team = false;
      body(t, n * k / size, n * (k + 1) / size);
    } else {
      const double t0 = omp_get_wtime();
      body(t, bound[t], bound[t + 1]);
      seconds[t] = omp_get_wtime() - t0;
    }
  }
  if (measured && whole_team) balance.learn(bound, seconds);
}

}  // namespace detail

/// Calls f(i) for i in [0, n), split over the OpenMP threads in contiguous ranges whose
/// sizes follow the threads' measured speed (detail::LoopBalance).
template <class F>
void parallelFor(std::size_t n, F&& f) {
  thread_local detail::LoopBalance balance;  // one per call site (and calling thread)
  detail::balancedRanges(balance, n, [&](int, std::size_t lo, std::size_t hi) {
    for (std::size_t i = lo; i < hi; ++i) f(i);
  });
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
  thread_local detail::LoopBalance balance;  // one per call site (and calling thread)
  detail::balancedRanges(
      balance, blocks,
      [&](int, std::size_t first, std::size_t last) {
        for (std::size_t b = first; b < last; ++b) {
          const std::size_t end = (b + 1) * kBlock < n ? (b + 1) * kBlock : n;
          out[b] = f(b * kBlock, end);
        }
      },
      2);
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
  thread_local detail::LoopBalance balance;  // one per call site (and calling thread)
  thread_local std::vector<double> part;     // one maximum per thread of the team
  part.assign(static_cast<std::size_t>(std::max(omp_get_max_threads(), 1)), init);
  double* const out = part.data();  // the calling thread's: the team writes through this
  detail::balancedRanges(balance, n, [&](int t, std::size_t lo, std::size_t hi) {
    double m = init;
    for (std::size_t i = lo; i < hi; ++i) {
      const double v = f(i);
      if (v > m) m = v;
    }
    out[t] = m;
  });
  double m = init;
  for (const double v : part)
    if (v > m) m = v;
  return m;
}

/// Sets the number of OpenMP threads used by every parallel loop; 0 keeps the default.
void setThreadCount(int threads);
/// Threads the parallel loops will use.
int threadCount();

}  // namespace greenmps
