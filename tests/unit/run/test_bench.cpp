// The bench's own arithmetic (run/bench.hpp): the paper's time step per resolution and the
// step time by tenth of the run.
#include <gtest/gtest.h>

#include <vector>

#include "run/bench.hpp"

using namespace greenmps;

TEST(Bench, WindowMediansOfHandMadeSeries) {
  // 1..20 in two windows: medians of 1..10 and 11..20 are 5.5 and 15.5 (even counts: the mean
  // of the two middle values).
  std::vector<double> v;
  for (int k = 1; k <= 20; ++k) v.push_back(k);
  EXPECT_EQ(windowMedians(v, 2), (std::vector<double>{5.5, 15.5}));
  // Outliers do not move a median: one 1000x step in each window of ten 1.0 steps.
  std::vector<double> steps(30, 1.0);
  steps[3] = steps[14] = steps[29] = 1000.0;
  EXPECT_EQ(windowMedians(steps, 3), (std::vector<double>{1.0, 1.0, 1.0}));
  // Uneven split: 7 values in 3 windows are [0,2), [2,4), [4,7).
  EXPECT_EQ(windowMedians({1, 2, 3, 4, 5, 6, 7}, 3), (std::vector<double>{1.5, 3.5, 6.0}));
  // Fewer values than windows: nothing to say.
  EXPECT_TRUE(windowMedians({1.0, 2.0}, 10).empty());
}

TEST(Bench, PaperTimeStepsOfTable3) {
  // SPEC §5 / paper Table 3: 0.2 ms at h1/l0 = 16 and 32, 0.1 ms at 64, 0.05 ms at 128,
  // 0.02 ms at 256.
  EXPECT_DOUBLE_EQ(paperTimeStep(16), 2e-4);
  EXPECT_DOUBLE_EQ(paperTimeStep(32), 2e-4);
  EXPECT_DOUBLE_EQ(paperTimeStep(64), 1e-4);
  EXPECT_DOUBLE_EQ(paperTimeStep(128), 5e-5);
  EXPECT_DOUBLE_EQ(paperTimeStep(256), 2e-5);
}
