// The resource estimate (run/estimate.hpp): close to the particles actually built, and an
// absurd resolution refused over the memory limit before anything is built.
#include <gtest/gtest.h>

#include "../test_helpers.hpp"
#include "case/case_error.hpp"
#include "case/geometry.hpp"
#include "run/estimate.hpp"

namespace greenmps {
namespace {

TEST(ResourceEstimate, IsCloseToTheParticlesBuilt) {
  for (const double l0 : {0.01, 0.004}) {
    const CaseConfig c = test::tankCase(0.5, 0.2, 0.3, l0);
    const ResourceEstimate e = estimateResources(c);
    const double built = static_cast<double>(buildParticles<2>(c).size());
    EXPECT_GT(e.particles, 0.9 * built) << "l0 = " << l0;
    EXPECT_LT(e.particles, 1.5 * built) << "l0 = " << l0;
    EXPECT_EQ(e.steps, 10.0);
  }
}

TEST(ResourceEstimate, RefusesAbsurdResolutionBeforeBuilding) {
  CaseConfig c = test::tankCase(0.5, 0.2, 0.3, 1e-7);
  c.fluids[0].line = 12;
  const ResourceEstimate e = estimateResources(c);
  EXPECT_GT(e.particles, 1e12);
  try {
    refuseOverMemory(c, e, 8e9, "--max-memory");
    FAIL() << "expected CaseError";
  } catch (const CaseError& err) {
    EXPECT_EQ(err.line(), 12);
    EXPECT_NE(err.message().find("--force"), std::string::npos) << err.what();
  }
  EXPECT_NO_THROW(refuseOverMemory(test::tankCase(0.5, 0.2, 0.3, 0.01),
                                   estimateResources(test::tankCase(0.5, 0.2, 0.3, 0.01)), 8e9,
                                   "--max-memory"));
}

}  // namespace
}  // namespace greenmps
