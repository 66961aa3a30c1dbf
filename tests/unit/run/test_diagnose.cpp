// The blow-up diagnosis (run/diagnose.hpp): the fastest particle, its pressure, compression and
// nearest neighbour, and the first non-finite particle with where it started.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "run/diagnose.hpp"

namespace greenmps {
namespace {

Particles<2> someParticles() {
  Particles<2> p;
  auto add = [&](double x, double y, double ux, double uy, Kind k, int id, double pnd) {
    p.position.emplace_back(x, y);
    p.velocity.emplace_back(ux, uy);
    p.pressure.push_back(1000.0 * id);
    p.pnd.push_back(pnd);
    p.kind.push_back(k);
    p.id.push_back(id);
  };
  add(0.0, 0.0, 1.0, 0.0, Kind::fluid, 1, 6.5);
  add(0.3, 0.4, -3.0, 4.0, Kind::fluid, 2, 13.0);  // fastest: |u| = 5
  add(0.3, 0.5, 9.0, 9.0, Kind::wall, 3, 6.5);     // faster, but not fluid
  add(0.9, 0.9, 4.5, 0.0, Kind::fluid, 4, 6.5);    // largest component, smaller |u|
  return p;
}

TEST(Diagnose, FastestIsAFluidParticle) {
  const Particles<2> p = someParticles();
  EXPECT_EQ(fastestFluid<2>(p), 1u);
  EXPECT_EQ(fastestFluid<2>(Particles<2>{}), 0u);  // none: p.size()
  Particles<2> q = someParticles();
  q.velocity[3] = {0.0, 1e300};  // |u|² overflows: named by its component
  EXPECT_EQ(fastestFluid<2>(q), 3u);
}

TEST(Diagnose, DescribesPressureCompressionAndNearestNeighbour) {
  const Particles<2> p = someParticles();
  // Particle id 2: nearest is the wall particle id 3 at 0.1 m = 0.5 l0 (l0 = 0.2 m);
  // pnd/pnd0 = 13 / 6.5 = 2.
  const std::string s = describeParticle<2>(p, 1, 0.2, 6.5);
  EXPECT_NE(s.find("particle id 2 at (0.3, 0.4) m"), std::string::npos) << s;
  EXPECT_NE(s.find("|u| = 5 m/s,"), std::string::npos) << s;
  EXPECT_NE(s.find("p = 2000 Pa,"), std::string::npos) << s;
  EXPECT_NE(s.find("pnd/pnd0 = 2,"), std::string::npos) << s;
  EXPECT_NE(s.find("nearest: id 3 (wall) at 0.5 l0"), std::string::npos) << s;
}

TEST(Diagnose, NonFiniteNamesTheFirstBadParticleAndWhereItStarted) {
  Particles<2> p = someParticles();
  // Indexed by id (here not the index: particle 1 has id 2), as the run loop keeps it.
  std::vector<Vec<2>> start(8, Vec<2>::Zero());
  for (std::size_t i = 0; i < p.size(); ++i)
    start[static_cast<std::size_t>(p.id[i])] = p.position[i];
  p.position[1][0] = std::numeric_limits<double>::quiet_NaN();
  const std::string s = describeNonFinite<2>(p, start);
  EXPECT_NE(s.find("fluid particle id 2 at (nan, 0.4) (at (0.3, 0.4) at the start of the step)"),
            std::string::npos)
      << s;
}

}  // namespace
}  // namespace greenmps
