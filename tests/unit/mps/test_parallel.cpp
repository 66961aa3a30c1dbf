// The parallel loops (mps/parallel.hpp): the balanced split follows the threads' speeds, and
// every item is visited once, with the same blocked sums on any thread count.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "mps/parallel.hpp"

using namespace greenmps;

// The balanced split of the parallel loops: the bounds always cover [0, n) in order, and
// the weights move to the measured speeds. A thread that took twice as long for the same
// items ends with a third of them (2:1 speeds), within 1 % after 20 runs (the step halves
// the distance each run).
TEST(Parallel, LoopBalanceFollowsTheThreadsSpeeds) {
  detail::LoopBalance balance;
  std::array<std::size_t, detail::LoopBalance::kMaxThreads + 1> bound{};
  std::array<double, detail::LoopBalance::kMaxThreads> seconds{};
  balance.split(1001, 2, bound);
  EXPECT_EQ(bound[0], 0u);
  EXPECT_EQ(bound[1], 501u);  // even at first (500.5 rounded)
  EXPECT_EQ(bound[2], 1001u);
  for (int run = 0; run < 20; ++run) {
    balance.split(100000, 2, bound);
    // Thread 0 does an item in 2 µs, thread 1 in 1 µs.
    seconds[0] = 2e-6 * static_cast<double>(bound[1] - bound[0]);
    seconds[1] = 1e-6 * static_cast<double>(bound[2] - bound[1]);
    balance.learn(bound, seconds);
  }
  EXPECT_NEAR(balance.weight[0], 1.0 / 3.0, 0.01);
  EXPECT_NEAR(balance.weight[0] + balance.weight[1], 1.0, 1e-12);
  // A run too short to measure teaches nothing.
  const double before = balance.weight[0];
  seconds[0] = 1e-7;
  balance.learn(bound, seconds);
  EXPECT_EQ(balance.weight[0], before);
  // Three threads, one of them stalled: it keeps a floor share, the bounds stay ordered.
  for (int run = 0; run < 20; ++run) {
    balance.split(9000, 3, bound);
    for (int t = 0; t < 3; ++t)
      seconds[t] = (t == 1 ? 1e-3 : 1e-7) * static_cast<double>(bound[t + 1] - bound[t]);
    balance.learn(bound, seconds);
  }
  balance.split(9000, 3, bound);
  EXPECT_GE(balance.weight[1], 0.2 / 3.0);  // at least a fifth of an even share
  EXPECT_LE(bound[1], bound[2]);
  EXPECT_EQ(bound[3], 9000u);
}

// Every item is visited once by balancedRanges for uneven shares (set by hand: in a release
// build the loops below are too short for the split to learn from them; in a sanitizer
// build they may learn, after the run), on 2 and 3 threads.
TEST(Parallel, BalancedRangesVisitEveryItemOnceForUnevenShares) {
  const int threads = threadCount();
  for (int team : {2, 3}) {
    setThreadCount(team);
    detail::LoopBalance balance;
    balance.threads = team;
    balance.weight.fill(0.0);
    if (team == 2) {
      balance.weight[0] = 0.9;
      balance.weight[1] = 0.1;
    } else {
      balance.weight[0] = 0.2 / 3.0;  // the floor share
      balance.weight[1] = 0.5;
      balance.weight[2] = 1.0 - 0.5 - 0.2 / 3.0;
    }
    for (std::size_t n : {std::size_t{5000}, std::size_t{12345}, std::size_t{100000}}) {
      std::vector<int> visits(n, 0);
      std::vector<int> by(n, -1);
      // The call may learn (in a slow build): compare with the share it ran with.
      const double share = balance.weight[0];
      detail::balancedRanges(balance, n, [&](int t, std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
          ++visits[i];
          by[i] = t;
        }
      });
      EXPECT_EQ(std::count(visits.begin(), visits.end(), 1), static_cast<long>(n)) << team;
      if (omp_get_max_threads() == team) {  // the first thread got about its share
        const auto first = static_cast<double>(std::count(by.begin(), by.end(), 0));
        EXPECT_NEAR(first / static_cast<double>(n), share, 0.05) << team << " " << n;
      }
    }
  }
  setThreadCount(threads);
}

// Every item is visited once by the loops as they run, and the blocked sums are the same on
// 1 and 2 threads, bit for bit.
TEST(Parallel, LoopsVisitEveryItemOnceAndSumTheSameOnAnyThreadCount) {
  const int threads = threadCount();
  std::vector<double> x(50000);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.37 * static_cast<double>(i));
  std::vector<double> sums;
  for (int t : {1, 2}) {
    setThreadCount(t);
    for (int run = 0; run < 5; ++run) {
      std::vector<int> visits(x.size(), 0);
      parallelFor(x.size(), [&](std::size_t i) { ++visits[i]; });
      EXPECT_EQ(std::count(visits.begin(), visits.end(), 1), static_cast<long>(x.size()));
      sums.push_back(deterministicSum(x.size(), [&](std::size_t i) { return x[i] * x[i]; }));
      EXPECT_EQ(parallelMax(x.size(), -1.0, [&](std::size_t i) { return x[i]; }),
                *std::max_element(x.begin(), x.end()));
    }
  }
  setThreadCount(threads);
  for (double s : sums) EXPECT_EQ(s, sums[0]);
}
