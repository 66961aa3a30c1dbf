// The case as plain data: what a case file says, with defaults filled in.
// Loaded and validated by case_loader; every other module reads only this.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "mps/method.hpp"

namespace greenmps {

using Point2 = std::array<double, 2>;

/// A closed region of the plane. Exactly one of the three forms is used:
///  - "box":     axis-aligned rectangle [min, max];
///  - "polygon": simple polygon through `points` (closed implicitly);
///  - "tank":    the walls around an open-top rectangular tank whose *interior* is
///               [min, max]: solid left of min.x, right of max.x and below min.y, up to max.y.
struct Shape {
  std::string kind;  // "box" | "polygon" | "tank"
  Point2 min{0.0, 0.0};
  Point2 max{0.0, 0.0};
  std::vector<Point2> points;
  int line = 0;  // line in the case file, for error messages
};

/// A region filled with fluid particles at t = 0.
struct FluidRegion {
  static constexpr double kMaxSpeed = 1e3;  // m/s per component of the initial velocity
  std::string name;
  Shape shape;
  Point2 velocity{0.0, 0.0};  // initial velocity [m/s]
  int line = 0;
};

/// A named rigid body made of wall + dummy particle layers (fixed in space).
struct Body {
  std::string name;
  std::vector<Shape> shapes;  // union of shapes
  int line = 0;
};

/// A measurement sampled every output interval into series/<name>.csv.
struct ProbeConfig {
  static constexpr double kMaxRadius = 100.0;  // l0: of a pressure radius, an elevation width
  std::string name;
  /// "force" (on `body`, optionally only its particles inside `region`),
  /// "pressure" (at `point`), "elevation" (free surface on the vertical line x = `x`),
  /// "volume" (fluid inside `region`), "front" (largest fluid x, the surge front).
  std::string type;
  std::string body;             // force
  bool has_region = false;      // force, volume
  Point2 region_min{0.0, 0.0};  // force, volume
  Point2 region_max{0.0, 0.0};
  Point2 point{0.0, 0.0};    // pressure
  std::string from = "all";  // pressure: which particles are averaged: "fluid" | "wall" | "all"
  double radius = 2.1;       // pressure: averaging radius in units of l0
  double x = 0.0;            // elevation: probe line
  double width = 1.0;        // elevation: half-width of the strip around x, in units of l0
  // elevation: "column" (the top of the water column standing on the floor in the strip) or
  // "highest" (the highest fluid particle in the strip, a droplet included)
  std::string measure = "column";
  int line = 0;
};

struct ParticlesConfig {
  static constexpr double kMaxSpacing = 1.0;  // m: the upper end of spacing's range
  double spacing = 0.0;                       // l0 [m], required
  int wall_layers = 3;                        // wall layer + dummy layers (paper: 3)
  // Random displacement of every fluid particle at generation, uniform in ±jitter·l0 per
  // coordinate (0: the lattice as it is), from a generator seeded with jitter_seed: one member
  // of an ensemble, for the run-to-run spread of a chaotic flow (docs/case-format.md).
  double jitter = 0.0;
  int jitter_seed = 1;
  // How fluid regions are filled: "square" (the lattice of spacing l0 the bodies are built
  // on) or "hexagonal" (rows fitted to each fluid box, pnd0 and λ0 summed over them:
  // packing.hpp, fitHexagonalRows; docs/case-format.md).
  std::string packing = "square";
};

struct TimeConfig {
  static constexpr double kMinStep = 1e-9;         // s: the ends of step's range
  static constexpr double kMaxStep = 1.0;          // s
  static constexpr double kMaxEnd = 1e6;           // s: of end, the intervals and gravity_ramp
  static constexpr double kMaxSteps = 1e12;        // end / step: more than any run can take
  static constexpr double kMaxWallInterval = 1e7;  // s of wall time between checkpoints
  double step = 0.0;                               // Δt [s], required
  double end = 0.0;                                // [s], required
  double output_interval = 1.0e-3;                 // series sampling [s]
  double snapshot_interval = 0.05;                 // VTU snapshots [s]; 0 = none
  double courant_max = 0.2;                        // C = max|u| Δt / l0
  std::string courant_action = "warn";             // "warn" | "adapt" | "stop"
  double step_min = 1.0e-7;                        // smallest Δt "adapt" may use [s]
  double checkpoint_interval = 0.1;  // checkpoint every this much simulated time [s]; 0 = off
  double checkpoint_wall_interval = 600.0;  // and every this many wall seconds; 0 = off
};

/// Settling before t = 0 ([settle]): the particles advance under the case's own method with
/// every fluid velocity damped, so that a run starts from the arrangement still water takes on
/// the method's lattice rather than from the generated one (docs/case-format.md).
struct SettleConfig {
  static constexpr double kMaxTime = 1000.0;  // [s]: the upper end of time's range
  double time = 0.0;                          // [s] of settling before t = 0; 0 = none
  double damping_time = 0.2;  // τ [s]: each step multiplies fluid velocities by exp(−Δt/τ)
  // [s]: the last part of the settling runs undamped, so that the run starts from the motion
  // the method keeps rather than from the damped state (0: damped to the end).
  double free_time = 0.0;

  /// Steps of settling at `step` (time rounded to whole steps, at least one; 0 = none).
  long steps(double step) const { return time > 0.0 ? std::max(1L, std::lround(time / step)) : 0L; }
  /// Of those, the last ones left undamped (free_time rounded to whole steps).
  long freeSteps(double step) const { return std::lround(free_time / step); }
};

struct PhysicsConfig {
  static constexpr double kMaxDensity = 1e5;    // kg/m³ (mercury: 13 546)
  static constexpr double kMaxViscosity = 1.0;  // m²/s (a million times water's)
  static constexpr double kMaxGravity = 100.0;  // m/s² per component (about 10 g)
  double density = 1001.0;                      // ρ [kg/m³]
  double kinematic_viscosity = 1.0e-6;          // ν [m²/s]
  Point2 gravity{0.0, -9.81};                   // g [m/s²]
  double gravity_ramp = 0.0;  // [s]: g grows as (1 − cos(π t/T))/2 over T; 0 = at once
};

struct DomainConfig {
  bool has_bounds = false;  // when false: the bounding box of all bodies and fluid, padded
  Point2 min{0.0, 0.0};
  Point2 max{0.0, 0.0};
  double max_outside_fraction = 0.01;  // stop when more fluid than this has left the domain
};

struct OutputConfig {
  bool vtk = true;
  bool log_every_step = true;
  // The width b [m] of the 2D section (a flume's, a deck's): > 0 adds the loads over b to the
  // series, force probes "Fx [N]", "Fy [N]", "F [N]" and volume probes "V [m^3]", beside the
  // per-unit-width columns, which stay as they are (SPEC §3's optional width factor). 0: off.
  double width = 0.0;
};

/// The paper's gratings have 45° slats (SPEC §3) but it does not say which way they lean.
/// Both values below are 45° slats, inclined one way or the other. Horizontal: 135, the slats
/// rising towards the sea, which turn the run-up passing between them back to sea; with the
/// mirror image (45) none of the paper's three C1 horizontal-grating findings is reproduced,
/// with 135 all three are (studies/slats.toml, docs/study/README.md "The sense of the slats").
/// Vertical: 45, the slats rising towards the sea as well.
inline constexpr double kSlatAngleHorizontal = 135.0;  // [deg]
inline constexpr double kSlatAngleVertical = 45.0;     // [deg]

/// [green_water] (SPEC §3): see green_water.hpp for what it expands into.
struct GreenWaterProtection {
  static constexpr double kMinSlatPitch = 1e-4;  // m: the ends of slat_pitch's range, [1e-4, 1]
  std::string type = "none";                     // "none" | "solid" | "grating"
  std::string orientation;      // "vertical" | "horizontal" (required unless type = none)
  double length = 0.0;          // lb [m]
  double thickness = 0.006;     // tb [m]
  std::string level = "below";  // horizontal only: "below" (top face at deck level) | "above"
  double slat_angle = 0.0;      // [deg], counter-clockwise from the plate's axis (default:
                                // kSlatAngleHorizontal / kSlatAngleVertical)
  double slat_pitch = 0.0;      // normal distance between slat centre lines [m] (default tb)
  double slat_thickness = 0.0;  // [m] (default tb/3)
  std::string file;             // where [green_water.protection] is, for the refusal
  int line = 0;
};

struct GreenWaterConfig {
  static constexpr double kMaxResolution = 1e5;  // h1/l0
  double h0 = 0.0;                               // reservoir column [m], required
  double h1 = 0.120;
  double tank_length = 1.0;
  double tank_height = 0.45;
  double reservoir_length = 0.30;
  double structure_x = 0.80;  // bow
  double deck_height = 0.150;
  double b0 = 0.18;
  double a0_height = 0.15;
  double a0_thickness = 0.02;
  double wp0_x = 0.70;
  double c0_height = 0.01;
  double resolution = 0.0;  // h1 / l0; 0 = not given (particles.spacing then required)
  GreenWaterProtection protection;
  int line = 0;  // line of [green_water]
};

struct CaseConfig {
  std::string source_file;  // path the case was read from
  /// The file a message about one of the case's lines names: "case" for a case built in code.
  std::string sourceName() const { return source_file.empty() ? "case" : source_file; }
  std::string name;  // [case] name, also the default run folder name
  std::string description;
  ParticlesConfig particles;
  TimeConfig time;
  PhysicsConfig physics;
  SettleConfig settle;
  Method method;
  DomainConfig domain;
  OutputConfig output;
  std::vector<FluidRegion> fluids;
  std::vector<Body> bodies;
  std::vector<ProbeConfig> probes;
  // The [green_water] table the fluids, bodies and probes were expanded from (recorded in
  // provenance.json for the report); absent for a generic case.
  std::optional<GreenWaterConfig> green_water;

  /// Steps of settling before t = 0, each of time.step (settle.time rounded to a whole step).
  long settleSteps() const { return settle.steps(time.step); }
  /// The simulated time of those steps [s]: the run's solver starts at −settleTime().
  double settleTime() const { return static_cast<double>(settleSteps()) * time.step; }
  /// The first of them whose velocities are damped (settle.free_time leaves the rest free).
  long settleDampedSteps() const {
    const long steps = settleSteps();
    if (steps == 0) return 0;  // free_time is unused without settling (and may be anything)
    return std::max(0L, steps - settle.freeSteps(time.step));
  }

  /// Index of the body named `body_name` (its particles' body id), or −1 when there is none.
  int bodyIndex(const std::string& body_name) const {
    for (std::size_t b = 0; b < bodies.size(); ++b)
      if (bodies[b].name == body_name) return static_cast<int>(b);
    return -1;
  }
};

}  // namespace greenmps
