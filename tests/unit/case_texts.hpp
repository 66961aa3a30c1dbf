// The case texts the case-layer tests share: a minimal and a rich case, the CaseError a text
// gives (EXPECT_CASE_ERROR), and two cases compared field by field.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "case/case_config.hpp"
#include "case/case_error.hpp"
#include "case/case_loader.hpp"

namespace greenmps::test {

/// The raw string without its first newline, so that line 1 is the line after R"(.
inline std::string doc(std::string_view text) {
  if (!text.empty() && text.front() == '\n') text.remove_prefix(1);
  return std::string(text);
}

/// A minimal valid case, 10 lines; tests append to it.
inline const std::string kMinimal = doc(R"(
[case]
name = "t"
[particles]
spacing = 0.01
[time]
step = 1e-4
end = 0.1
[[fluid]]
name = "water"
box = { min = [0, 0], max = [0.5, 0.5] }
)");

/// Loads `text` and returns the CaseError; fails the test when it loads.
inline CaseError loadError(const std::string& text,
                           const std::vector<std::string>& overrides = {}) {
  try {
    loadCaseFromString(text, "case.toml", overrides);
  } catch (const CaseError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a CaseError for:\n" << text;
  return CaseError("", -1, "");
}

#define EXPECT_CASE_ERROR(text, expected) \
  EXPECT_STREQ(::greenmps::test::loadError(text).what(), expected)

inline const std::string kRich = doc(R"(
# the green-water tank, reduced
[case]
name = "green_water-C4.v1"
description = "wet dam break"

[particles]
spacing = 0.001875
wall_layers = 4

[time]
step = 1e-4
end = 2
output_interval = 2e-3
snapshot_interval = 0
courant_max = 0.25
courant_action = "adapt"
step_min = 1e-6

[physics]
density = 1000
kinematic_viscosity = 0
gravity = [0.5, -9.80665]

[method]
re_small = 2.4
re_large = 3.1
pressure_gradient = "difference"
source_pnd = "predicted"
source_velocity = "start"
compressibility = 0
disturbance_speed = 2.5
surface_beta = 0.97
surface_delta = 0.25
dummy_in_gradient = "zero"
shifting = "velocity"
shifting_coefficient = 1.5
collision = "none"
collision_distance = 0.45
collision_restitution = 0
ppe_tolerance = 1e-9
ppe_max_iterations = 500
ppe_preconditioner = "none"
neighbor_skin = 0

[domain]
min = [-0.1, -0.1]
max = [1.1, 0.6]
max_outside_fraction = 0.05

[output]
vtk = false
log_every_step = false
width = 0.3

[[fluid]]
name = "reservoir"
box = { min = [0, 0], max = [0.3, 0.3] }

[[fluid]]
name = "downstream"
velocity = [0.1, 0]
polygon = [[0.3, 0], [0.8, 0], [0.8, 0.12], [0.3, 0.12]]

[[body]]
name = "tank"
tank = { min = [0, 0], max = [1, 0.45] }

[[body]]
name = "structure"
shapes = [
  { box = { min = [0.8, 0], max = [1, 0.15] } },
  { polygon = [[0.98, 0.15], [1, 0.15], [1, 0.3]] },
]

[[probe]]
name = "deck_b0"
type = "force"
body = "structure"
region = { min = [0.8, 0.14], max = [0.98, 0.16] }

[[probe]]
name = "wall_a0"
type = "force"
body = "structure"

[[probe]]
name = "pressure_c0"
type = "pressure"
point = [0.98, 0.16]
from = "wall"
radius = 3

[[probe]]
name = "wave_wp0"
type = "elevation"
x = 0.7
width = 1.5
measure = "highest"

[[probe]]
name = "volume_r0"
type = "volume"
region = { min = [0.8, 0.15], max = [0.98, 1] }

[[probe]]
name = "front"
type = "front"
)");

/// Every field except the source lines, which differ between the file and its re-serialisation.
inline void expectEqualCases(const CaseConfig& a, const CaseConfig& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.particles.spacing, b.particles.spacing);
  EXPECT_EQ(a.particles.wall_layers, b.particles.wall_layers);
  EXPECT_EQ(a.particles.jitter, b.particles.jitter);
  EXPECT_EQ(a.particles.jitter_seed, b.particles.jitter_seed);
  EXPECT_EQ(a.particles.packing, b.particles.packing);
  EXPECT_EQ(a.time.step, b.time.step);
  EXPECT_EQ(a.time.end, b.time.end);
  EXPECT_EQ(a.time.output_interval, b.time.output_interval);
  EXPECT_EQ(a.time.snapshot_interval, b.time.snapshot_interval);
  EXPECT_EQ(a.time.courant_max, b.time.courant_max);
  EXPECT_EQ(a.time.courant_action, b.time.courant_action);
  EXPECT_EQ(a.time.step_min, b.time.step_min);
  EXPECT_EQ(a.physics.density, b.physics.density);
  EXPECT_EQ(a.physics.kinematic_viscosity, b.physics.kinematic_viscosity);
  EXPECT_EQ(a.physics.gravity, b.physics.gravity);
  EXPECT_EQ(a.settle.time, b.settle.time);
  EXPECT_EQ(a.settle.damping_time, b.settle.damping_time);
  EXPECT_EQ(a.settle.free_time, b.settle.free_time);
  const Method& m = a.method;
  const Method& n = b.method;
  EXPECT_EQ(m.re_small, n.re_small);
  EXPECT_EQ(m.re_large, n.re_large);
  EXPECT_EQ(m.pressure_gradient, n.pressure_gradient);
  EXPECT_EQ(m.source_pnd, n.source_pnd);
  EXPECT_EQ(m.source_velocity, n.source_velocity);
  EXPECT_EQ(m.compressibility, n.compressibility);
  EXPECT_EQ(m.disturbance_speed, n.disturbance_speed);
  EXPECT_EQ(m.surface_beta, n.surface_beta);
  EXPECT_EQ(m.surface_delta, n.surface_delta);
  EXPECT_EQ(m.wall_surface, n.wall_surface);
  EXPECT_EQ(m.surface_hysteresis, n.surface_hysteresis);
  EXPECT_EQ(m.surface_band, n.surface_band);
  EXPECT_EQ(m.ppe_laplacian, n.ppe_laplacian);
  EXPECT_EQ(m.negative_pressure, n.negative_pressure);
  EXPECT_EQ(m.dummy_in_gradient, n.dummy_in_gradient);
  EXPECT_EQ(m.shifting, n.shifting);
  EXPECT_EQ(m.shifting_coefficient, n.shifting_coefficient);
  EXPECT_EQ(m.collision, n.collision);
  EXPECT_EQ(m.collision_distance, n.collision_distance);
  EXPECT_EQ(m.collision_restitution, n.collision_restitution);
  EXPECT_EQ(m.ppe_tolerance, n.ppe_tolerance);
  EXPECT_EQ(m.ppe_max_iterations, n.ppe_max_iterations);
  EXPECT_EQ(m.ppe_preconditioner, n.ppe_preconditioner);
  EXPECT_EQ(m.neighbor_skin, n.neighbor_skin);
  EXPECT_EQ(a.domain.has_bounds, b.domain.has_bounds);
  EXPECT_EQ(a.domain.min, b.domain.min);
  EXPECT_EQ(a.domain.max, b.domain.max);
  EXPECT_EQ(a.domain.max_outside_fraction, b.domain.max_outside_fraction);
  EXPECT_EQ(a.output.vtk, b.output.vtk);
  EXPECT_EQ(a.output.log_every_step, b.output.log_every_step);
  EXPECT_EQ(a.output.width, b.output.width);
  auto expectEqualShapes = [](const Shape& s, const Shape& t) {
    EXPECT_EQ(s.kind, t.kind);
    EXPECT_EQ(s.min, t.min);
    EXPECT_EQ(s.max, t.max);
    EXPECT_EQ(s.points, t.points);
  };
  ASSERT_EQ(a.fluids.size(), b.fluids.size());
  for (std::size_t i = 0; i < a.fluids.size(); ++i) {
    EXPECT_EQ(a.fluids[i].name, b.fluids[i].name);
    EXPECT_EQ(a.fluids[i].velocity, b.fluids[i].velocity);
    expectEqualShapes(a.fluids[i].shape, b.fluids[i].shape);
  }
  ASSERT_EQ(a.bodies.size(), b.bodies.size());
  for (std::size_t i = 0; i < a.bodies.size(); ++i) {
    EXPECT_EQ(a.bodies[i].name, b.bodies[i].name);
    ASSERT_EQ(a.bodies[i].shapes.size(), b.bodies[i].shapes.size());
    for (std::size_t j = 0; j < a.bodies[i].shapes.size(); ++j) {
      expectEqualShapes(a.bodies[i].shapes[j], b.bodies[i].shapes[j]);
    }
  }
  ASSERT_EQ(a.probes.size(), b.probes.size());
  for (std::size_t i = 0; i < a.probes.size(); ++i) {
    const ProbeConfig& p = a.probes[i];
    const ProbeConfig& q = b.probes[i];
    EXPECT_EQ(p.name, q.name);
    EXPECT_EQ(p.type, q.type);
    EXPECT_EQ(p.body, q.body);
    EXPECT_EQ(p.has_region, q.has_region);
    EXPECT_EQ(p.region_min, q.region_min);
    EXPECT_EQ(p.region_max, q.region_max);
    EXPECT_EQ(p.point, q.point);
    EXPECT_EQ(p.from, q.from);
    EXPECT_EQ(p.radius, q.radius);
    EXPECT_EQ(p.x, q.x);
    EXPECT_EQ(p.width, q.width);
    EXPECT_EQ(p.measure, q.measure);
  }
}

}  // namespace greenmps::test
