// Small builders shared by the unit tests.
#pragma once

#include <random>

#include "case/case_config.hpp"
#include "mps/particles.hpp"

namespace greenmps::test {

/// A square lattice block of fluid particles [0, nx) × [0, ny) times l0, centred nodes.
inline Particles<2> fluidBlock(int nx, int ny, double l0) {
  Particles<2> p;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) p.add(Vec<2>((i + 0.5) * l0, (j + 0.5) * l0), Kind::fluid, -1);
  return p;
}

/// A still-water tank: interior [0, width] × [0, top], water up to depth, spacing l0.
inline CaseConfig tankCase(double width, double depth, double top, double l0) {
  CaseConfig c;
  c.source_file = "test.toml";
  c.name = "test";
  c.particles.spacing = l0;
  c.time.step = 1e-4;
  c.time.end = 1e-3;
  FluidRegion water;
  water.name = "water";
  water.shape.kind = "box";
  water.shape.min = {0.0, 0.0};
  water.shape.max = {width, depth};
  c.fluids.push_back(water);
  Body tank;
  tank.name = "tank";
  Shape s;
  s.kind = "tank";
  s.min = {0.0, 0.0};
  s.max = {width, top};
  tank.shapes.push_back(s);
  c.bodies.push_back(tank);
  return c;
}

}  // namespace greenmps::test
