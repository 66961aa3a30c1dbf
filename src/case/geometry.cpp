// Lattice-based particle generation for fluid regions and wall/dummy layered bodies.
#include "case/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace greenmps {

namespace {

bool polygonContains(const std::vector<Point2>& pts, double x, double y) {
  bool inside = false;
  for (std::size_t a = 0, b = pts.size() - 1; a < pts.size(); b = a++) {
    const double xa = pts[a][0], ya = pts[a][1], xb = pts[b][0], yb = pts[b][1];
    if ((ya > y) != (yb > y) && x < (xb - xa) * (y - ya) / (yb - ya) + xa) inside = !inside;
  }
  return inside;
}

struct Box {
  double x0 = std::numeric_limits<double>::max(), y0 = std::numeric_limits<double>::max();
  double x1 = std::numeric_limits<double>::lowest(), y1 = std::numeric_limits<double>::lowest();
  void add(double x, double y) {
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  }
};

void addShapeBounds(const Shape& s, double pad, Box& box) {
  if (s.kind == "polygon") {
    for (const auto& q : s.points) box.add(q[0], q[1]);
  } else if (s.kind == "tank") {
    box.add(s.min[0] - pad, s.min[1] - pad);
    box.add(s.max[0] + pad, s.max[1]);
  } else {
    box.add(s.min[0], s.min[1]);
    box.add(s.max[0], s.max[1]);
  }
}

}  // namespace

template <int Dim>
void jitterFluid(Particles<Dim>& p, double amplitude, int seed) {
  // std::mt19937_64's sequence is fixed by the standard, the uniform variate is made from
  // its raw output here (std::uniform_real_distribution is library-specific) with exact
  // operations, and the displacement is added with one correctly rounded std::fma (a
  // compiler free to contract a * b + c would round differently on CPUs with and without
  // FMA): a seed gives the same particles with any compiler, library and CPU.
  std::mt19937_64 random(static_cast<std::uint64_t>(seed));
  auto uniform = [&random] {  // in [−1, 1)
    return 2.0 * static_cast<double>(random() >> 11) * 0x1.0p-53 - 1.0;
  };
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind[i] != Kind::fluid) continue;
    for (int d = 0; d < Dim; ++d)
      p.position[i][d] = std::fma(amplitude, uniform(), p.position[i][d]);
  }
}

template <int Dim>
BuiltBounds<Dim> builtBounds(const Particles<Dim>& p, int body, double l0) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  BuiltBounds<Dim> b;
  b.min.fill(inf);
  b.max.fill(-inf);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.body[i] != body || p.kind[i] == Kind::fluid) continue;
    for (int d = 0; d < Dim; ++d) {
      b.min[d] = std::min(b.min[d], p.position[i][d] - 0.5 * l0);
      b.max[d] = std::max(b.max[d], p.position[i][d] + 0.5 * l0);
    }
  }
  if (!std::isfinite(b.min[0])) {
    b.min.fill(std::numeric_limits<double>::quiet_NaN());
    b.max.fill(std::numeric_limits<double>::quiet_NaN());
  }
  return b;
}

template <int Dim>
GreenWaterAsBuilt greenWaterAsBuilt(const CaseConfig& config, const Particles<Dim>& p) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  const double l0 = config.particles.spacing;
  auto bounds = [&](const std::string& name) {
    const int b = config.bodyIndex(name);
    if (b >= 0) return builtBounds(p, b, l0);
    BuiltBounds<Dim> none;
    none.min.fill(nan);
    none.max.fill(nan);
    return none;
  };
  const BuiltBounds<Dim> structure = bounds("structure");
  GreenWaterAsBuilt built{structure.max[1], nan, nan};
  if (!config.green_water || config.green_water->protection.type == "none") return built;
  const BuiltBounds<Dim> b = bounds("protection");
  if (config.green_water->protection.orientation == "vertical") {
    built.protection_length = b.max[1] - built.deck_height;
    built.protection_thickness = b.max[0] - b.min[0];
  } else {
    built.protection_length = structure.min[0] - b.min[0];
    built.protection_thickness = b.max[1] - b.min[1];
  }
  return built;
}

template <int Dim>
BuiltBounds<Dim> guardBox(const CaseConfig& config, const Particles<Dim>& p) {
  static_assert(Dim == 2, "[domain]'s bounds are 2D points (3D: issue 44)");
  if (config.domain.has_bounds) return {config.domain.min, config.domain.max};
  BuiltBounds<Dim> box;
  box.min.fill(1e300);
  box.max.fill(-1e300);
  for (const auto& x : p.position) {
    for (int d = 0; d < Dim; ++d) {
      box.min[d] = std::min(box.min[d], x[d]);
      box.max[d] = std::max(box.max[d], x[d]);
    }
  }
  double margin = 0.0;
  for (int d = 0; d < Dim; ++d) margin = std::max(margin, 0.5 * (box.max[d] - box.min[d]));
  for (int d = 0; d < Dim; ++d) {
    box.min[d] -= margin;
    box.max[d] += margin;
  }
  return box;
}

bool shapeContains(const Shape& s, double x, double y, double l0, int layers) {
  if (s.kind == "box") return x > s.min[0] && x < s.max[0] && y > s.min[1] && y < s.max[1];
  if (s.kind == "polygon") return polygonContains(s.points, x, y);
  // tank: the walls around the interior [min, max], open at the top.
  const double pad = layers * l0;
  const bool in_envelope =
      x > s.min[0] - pad && x < s.max[0] + pad && y > s.min[1] - pad && y < s.max[1];
  const bool in_interior = x > s.min[0] && x < s.max[0] && y > s.min[1];
  return in_envelope && !in_interior;
}

namespace {

/// The square lattice of spacing l0 over every fluid and body: node (i, j) at
/// ((i + i0 + ½) l0, (j + j0 + ½) l0), nodes stored row by row.
struct Lattice {
  double l0 = 0.0;
  long i0 = 0, j0 = 0, nx = 0, ny = 0;
  std::size_t node(long i, long j) const { return static_cast<std::size_t>(j * nx + i); }
  std::size_t nodes() const { return static_cast<std::size_t>(nx * ny); }
  double x(long i) const { return (static_cast<double>(i + i0) + 0.5) * l0; }
  double y(long j) const { return (static_cast<double>(j + j0) + 0.5) * l0; }
  bool inside(long i, long j) const { return i >= 0 && j >= 0 && i < nx && j < ny; }
};

Lattice latticeOver(const CaseConfig& config) {
  Lattice lat;
  lat.l0 = config.particles.spacing;
  const double pad = config.particles.wall_layers * lat.l0;
  Box box;
  for (const auto& f : config.fluids) addShapeBounds(f.shape, pad, box);
  for (const auto& b : config.bodies)
    for (const auto& s : b.shapes) addShapeBounds(s, pad, box);
  // Exactly the nodes whose centres lie inside the bounds: a padding node outside a tank
  // would be non-solid and turn the tank's outer face into a wetted wall.
  // Counted in doubles and checked before any conversion: a body 1e300 m away (run with
  // --force past the memory estimate) would otherwise overflow the integer node indices.
  constexpr double kSnap = 1e-9;
  const double i0 = std::floor(box.x0 / lat.l0 + kSnap);
  const double j0 = std::floor(box.y0 / lat.l0 + kSnap);
  const double nx = std::ceil(box.x1 / lat.l0 - kSnap) - i0;
  const double ny = std::ceil(box.y1 / lat.l0 - kSnap) - j0;
  constexpr double kMaxIndex = 1e15;  // node indices stay exact integers in a double and a long
  const bool fits = nx > 0.0 && ny > 0.0 && nx * ny <= 2.0e9;
  if (!(fits && std::abs(i0) < kMaxIndex && std::abs(j0) < kMaxIndex)) {
    char text[160];
    std::snprintf(text, sizeof text, "the lattice for spacing %g m has %.6g x %.6g nodes", lat.l0,
                  nx, ny);
    throw GeometryError(std::string(text) +
                        (fits ? " at lattice indices past 1e15 (a shape too far from the origin):"
                                " move the case's shapes near the origin"
                              : ": choose a larger particles.spacing or a smaller region"));
  }
  lat.i0 = static_cast<long>(i0);
  lat.j0 = static_cast<long>(j0);
  lat.nx = static_cast<long>(nx);
  lat.ny = static_cast<long>(ny);
  return lat;
}

/// Body index of each solid node (the first body that contains it), −1 elsewhere.
std::vector<std::int32_t> solidNodes(const CaseConfig& config, const Lattice& lat) {
  const int layers = config.particles.wall_layers;
  std::vector<std::int32_t> solid(lat.nodes(), -1);
  for (long j = 0; j < lat.ny; ++j)
    for (long i = 0; i < lat.nx; ++i)
      for (std::size_t b = 0; b < config.bodies.size() && solid[lat.node(i, j)] < 0; ++b)
        for (const auto& s : config.bodies[b].shapes)
          if (shapeContains(s, lat.x(i), lat.y(j), lat.l0, layers)) {
            solid[lat.node(i, j)] = static_cast<std::int32_t>(b);
            break;
          }
  return solid;
}

/// Outside a tank's walls (and below its top) lies the void: never wetted, so it seeds no
/// wall layer even when another shape widens the lattice beyond the tank.
std::vector<std::uint8_t> voidNodes(const CaseConfig& config, const Lattice& lat,
                                    const std::vector<std::int32_t>& solid) {
  const double pad = config.particles.wall_layers * lat.l0;
  std::vector<std::uint8_t> void_node(lat.nodes(), 0);
  for (long j = 0; j < lat.ny; ++j)
    for (long i = 0; i < lat.nx; ++i)
      if (solid[lat.node(i, j)] < 0)
        for (const auto& b : config.bodies)
          for (const auto& s : b.shapes)
            if (s.kind == "tank" && lat.y(j) < s.max[1] &&
                !(lat.x(i) > s.min[0] - pad && lat.x(i) < s.max[0] + pad &&
                  lat.y(j) > s.min[1] - pad))
              void_node[lat.node(i, j)] = 1;
  return void_node;
}

/// Layer of each solid node: Chebyshev distance to the nearest wettable non-solid node,
/// found by dilation, up to `layers` (0 deeper). Nodes beyond the lattice edge and void nodes
/// seed nothing.
std::vector<int> wallLayers(const Lattice& lat, const std::vector<std::int32_t>& solid,
                            const std::vector<std::uint8_t>& void_node, int layers) {
  std::vector<int> layer(lat.nodes(), 0);
  for (int k = 1; k <= layers; ++k) {
    for (long j = 0; j < lat.ny; ++j)
      for (long i = 0; i < lat.nx; ++i) {
        const std::size_t c = lat.node(i, j);
        if (solid[c] < 0 || layer[c] != 0) continue;
        bool touches = false;
        for (long dj = -1; dj <= 1 && !touches; ++dj)
          for (long di = -1; di <= 1 && !touches; ++di) {
            if (!lat.inside(i + di, j + dj)) continue;
            const std::size_t q = lat.node(i + di, j + dj);
            touches = (k == 1) ? (solid[q] < 0 && !void_node[q]) : layer[q] == k - 1;
          }
        if (touches) layer[c] = -k;  // mark; committed after the sweep
      }
    for (auto& v : layer)
      if (v == -k) v = k;
  }
  return layer;
}

/// The area vector of a first-layer node: l0 times the outward normal of each of its four
/// faces that borders a wettable node.
Vec<2> faceArea(const Lattice& lat, long i, long j, const std::vector<std::int32_t>& solid,
                const std::vector<std::uint8_t>& void_node) {
  Vec<2> area = Vec<2>::Zero();
  const long di[4] = {1, -1, 0, 0};
  const long dj[4] = {0, 0, 1, -1};
  for (int f = 0; f < 4; ++f) {
    if (!lat.inside(i + di[f], j + dj[f])) continue;
    const std::size_t q = lat.node(i + di[f], j + dj[f]);
    if (solid[q] < 0 && !void_node[q])
      area += lat.l0 * Vec<2>(static_cast<double>(di[f]), static_cast<double>(dj[f]));
  }
  return area;
}

/// Adds the hexagonal rows of fitHexagonalRows in a box fluid region; returns how many.
std::size_t addHexagonalRows(Particles<2>& p, const FluidRegion& f, double l0) {
  const Shape& s = f.shape;
  const HexagonalRows rows = fitHexagonalRows(s, l0);
  const Vec<2> velocity(f.velocity[0], f.velocity[1]);
  std::size_t added = 0;
  for (long k = 0; k < rows.rows; ++k) {
    const bool odd = k % 2 != 0;
    const double y = s.min[1] + (static_cast<double>(k) + 0.5) * rows.h;
    for (long m = 0; m < rows.columns - (odd ? 1 : 0); ++m) {
      const double x = s.min[0] + (static_cast<double>(m) + (odd ? 1.0 : 0.5)) * rows.a;
      p.add(Vec<2>(x, y), Kind::fluid, -1, velocity);
      ++added;
    }
  }
  return added;
}

}  // namespace

RowLattice fluidLattice(const CaseConfig& config) {
  const double l0 = config.particles.spacing;
  if (config.particles.packing != "hexagonal" || config.fluids.empty()) return {l0, l0, 0.0};
  const Shape& s = config.fluids.front().shape;
  const HexagonalRows rows = fitHexagonalRows(s, l0);
  return {rows.a, rows.h, 0.5};
}

LatticeConstants fluidLatticeConstants(const CaseConfig& config, double re) {
  if (config.particles.packing != "hexagonal")
    return latticeConstants<2>(re, config.particles.spacing);
  return rowLatticeConstants(re, fluidLattice(config));
}

template <int Dim>
SolverSetup solverSetup(const CaseConfig& config) {
  const double l0 = config.particles.spacing;
  const auto lattice = [&](double re) {
    if constexpr (Dim == 2) {
      return fluidLatticeConstants(config, re);
    } else {
      if (config.particles.packing != "square")
        throw std::invalid_argument("particles.packing = \"" + config.particles.packing +
                                    "\" is 2D only: use \"square\" in 3D");
      return latticeConstants<3>(re, l0);
    }
  };
  SolverSetup s;
  s.method = config.method;
  s.spacing = l0;
  s.density = config.physics.density;
  s.viscosity = config.physics.kinematic_viscosity;
  s.gravity = {config.physics.gravity[0], config.physics.gravity[1], 0.0};
  s.gravity_ramp = config.physics.gravity_ramp;
  // A settling run starts at t = −(settle steps) Δt; gravity's ramp starts with it.
  s.ramp_origin = -config.settleTime();
  s.small = lattice(config.method.re_small * l0);
  s.large = lattice(config.method.re_large * l0);
  return s;
}
template SolverSetup solverSetup<2>(const CaseConfig&);
template SolverSetup solverSetup<3>(const CaseConfig&);

template <int Dim>
Particles<Dim> buildParticles(const CaseConfig& config) {
  static_assert(Dim == 2, "the case format's shapes are 2D (3D: issue 44)");
  const int layers = config.particles.wall_layers;
  const Lattice lat = latticeOver(config);
  const std::vector<std::int32_t> solid = solidNodes(config, lat);
  const std::vector<std::uint8_t> void_node = voidNodes(config, lat, solid);
  const std::vector<int> layer = wallLayers(lat, solid, void_node, layers);

  Particles<2> p;
  std::vector<std::size_t> fluid_count(config.fluids.size(), 0);
  const bool hexagonal = config.particles.packing == "hexagonal";
  for (long j = 0; j < lat.ny; ++j)
    for (long i = 0; i < lat.nx; ++i) {
      const std::size_t c = lat.node(i, j);
      const Vec<2> x(lat.x(i), lat.y(j));
      if (void_node[c]) continue;
      if (solid[c] >= 0) {
        if (layer[c] == 1)
          p.add(x, Kind::wall, solid[c], Vec<2>::Zero(), faceArea(lat, i, j, solid, void_node));
        else if (layer[c] > 1)
          p.add(x, Kind::dummy, solid[c]);
        continue;  // layer 0: deeper than the wall layers, hollow
      }
      for (std::size_t f = 0; f < config.fluids.size() && !hexagonal; ++f) {
        if (shapeContains(config.fluids[f].shape, x[0], x[1], lat.l0, layers)) {
          const auto& v = config.fluids[f].velocity;
          p.add(x, Kind::fluid, -1, Vec<2>(v[0], v[1]));
          ++fluid_count[f];
          break;
        }
      }
    }
  if (hexagonal)
    for (std::size_t f = 0; f < config.fluids.size(); ++f)
      fluid_count[f] = addHexagonalRows(p, config.fluids[f], lat.l0);
  if (config.particles.jitter > 0.0)
    jitterFluid(p, config.particles.jitter * lat.l0, config.particles.jitter_seed);
  for (std::size_t f = 0; f < config.fluids.size(); ++f)
    if (fluid_count[f] == 0)
      throw GeometryError(config.source_file + ":" + std::to_string(config.fluids[f].line) +
                          ": fluid \"" + config.fluids[f].name +
                          "\" holds no particle at spacing " + std::to_string(lat.l0) +
                          " m (it is thinner than l0 or covered by a body)");
  return p;
}

template Particles<2> buildParticles<2>(const CaseConfig&);
template void jitterFluid<2>(Particles<2>&, double, int);
template void jitterFluid<3>(Particles<3>&, double, int);
template BuiltBounds<2> builtBounds<2>(const Particles<2>&, int, double);
template BuiltBounds<3> builtBounds<3>(const Particles<3>&, int, double);
template GreenWaterAsBuilt greenWaterAsBuilt<2>(const CaseConfig&, const Particles<2>&);
template BuiltBounds<2> guardBox<2>(const CaseConfig&, const Particles<2>&);

}  // namespace greenmps
