// The probe types: force on a body, pressure at a point, free-surface elevation, fluid
// volume in a box, surge-front position.
#include "run/probes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "case/case_error.hpp"
#include "case/geometry.hpp"
#include "mps/kernel.hpp"

namespace greenmps {

namespace {

template <int Dim>
bool inRegion(const ProbeConfig& c, const Vec<Dim>& x) {
  if (!c.has_region) return true;
  for (int d = 0; d < std::min(Dim, 2); ++d)
    if (x[d] < c.region_min[d] || x[d] > c.region_max[d]) return false;
  return true;
}

/// The width b of a 2D section (output.width), 0 when off or in 3D, where every load is
/// already whole.
template <int Dim>
double sectionWidth(const CaseConfig& run_case) {
  return Dim == 2 ? run_case.output.width : 0.0;
}

/// The per-unit-width values of a 2D sample followed, when b > 0, by the same values times b.
void appendOverWidth(std::vector<double>& values, double width) {
  if (width <= 0.0) return;
  const std::size_t n = values.size();
  for (std::size_t k = 0; k < n; ++k) values.push_back(values[k] * width);
}

/// F = −Σ_{i ∈ body, wall} P_i S_i: the pressure the fluid exerts on the body's wetted
/// faces, S_i being the outward face-area vector of wall particle i (per unit width in 2D;
/// with output.width = b the columns over b follow).
/// Viscous stresses are left out (ν = 1e−6 m²/s makes them negligible for these loads).
template <int Dim>
class ForceProbe : public Probe<Dim> {
 public:
  ForceProbe(const ProbeConfig& c, int body, double width)
      : Probe<Dim>(c.name), config_(c), body_(body), width_(width) {}
  std::vector<std::string> columns() const override {
    const char* axes[3] = {"Fx", "Fy", "Fz"};
    std::vector<std::string> cols;
    auto add = [&](const char* unit) {
      for (int d = 0; d < Dim; ++d) cols.push_back(std::string(axes[d]) + unit);
      cols.push_back(std::string("F") + unit);
    };
    add(Dim == 2 ? " [N/m]" : " [N]");
    if (width_ > 0.0) add(" [N]");
    return cols;
  }
  std::vector<double> sample(const Particles<Dim>& p) const override {
    Vec<Dim> f = Vec<Dim>::Zero();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.kind[i] == Kind::wall && p.body[i] == body_ && inRegion<Dim>(config_, p.position[i]))
        f -= p.pressure[i] * p.area[i];
    std::vector<double> out(f.data(), f.data() + Dim);
    out.push_back(f.norm());
    appendOverWidth(out, width_);
    return out;
  }

 private:
  ProbeConfig config_;
  int body_;
  double width_;
};

/// Shepard average Σ w P / Σ w, w = w(r, R) with R = radius·l0, over the particles of the
/// chosen kinds (never dummy) around the point. On a wall ("wall") it reads the wall
/// particles' own PPE pressures, so it needs no offset into the fluid at any spacing.
template <int Dim>
class PressureProbe : public Probe<Dim> {
 public:
  PressureProbe(const ProbeConfig& c, double l0)
      : Probe<Dim>(c.name), fluid_(c.from != "wall"), wall_(c.from != "fluid") {
    radius_ = c.radius * l0;
    for (int d = 0; d < std::min(Dim, 2); ++d) point_[d] = c.point[d];
  }
  std::vector<std::string> columns() const override { return {"p [Pa]"}; }
  std::vector<double> sample(const Particles<Dim>& p) const override {
    double sw = 0.0, swp = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Kind k = p.kind[i];
      if (k == Kind::dummy || (k == Kind::fluid && !fluid_) || (k == Kind::wall && !wall_))
        continue;
      const double w = weight((p.position[i] - point_).norm(), radius_);
      sw += w;
      swp += w * p.pressure[i];
    }
    return {sw > 0.0 ? swp / sw : 0.0};
  }

 private:
  bool fluid_, wall_;  // from: "fluid", "wall" or "all" (both), resolved once
  Vec<Dim> point_ = Vec<Dim>::Zero();
  double radius_;
};

/// The free-surface elevation on the vertical line x = x_p, from the fluid particles in the
/// strip |x − x_p| ≤ width·l0 (absolute y; 0 when the strip holds no water):
///  - "column": the top of the water column that stands on the floor, as a wave gauge reads
///    it. The strip's fluid centres, sorted upwards from the lowest, belong to one column
///    while each is within kColumnGap of the one below it (a row is l0 apart, so a missing
///    particle does not break it); η = the last one + l0/2. The column stands on the floor
///    when its lowest particle is within kColumnGap of the strip's highest solid face below it
///    (wall or dummy centre + l0/2), or when no solid lies below; else the strip holds only
///    spray over a dry floor and η = 0. A droplet or a jet above the column is not water
///    standing at the gauge, and is not read.
///  - "highest": the highest fluid centre + l0/2, spray included (the first gauge's reading).
template <int Dim>
class ElevationProbe : public Probe<Dim> {
 public:
  static constexpr double kColumnGap = 2.0;  // [l0]

  ElevationProbe(const ProbeConfig& c, double l0)
      : Probe<Dim>(c.name),
        x_(c.x),
        half_(c.width * l0),
        l0_(l0),
        highest_(c.measure == "highest") {}
  std::vector<std::string> columns() const override { return {"eta [m]"}; }
  std::vector<double> sample(const Particles<Dim>& p) const override {
    ys_.clear();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.kind[i] == Kind::fluid && std::abs(p.position[i][0] - x_) <= half_)
        ys_.push_back(p.position[i][1]);
    if (ys_.empty()) return {0.0};
    std::sort(ys_.begin(), ys_.end());
    if (highest_) return {ys_.back() + 0.5 * l0_};
    const double gap = kColumnGap * l0_;
    double floor = std::numeric_limits<double>::lowest();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.kind[i] != Kind::fluid && std::abs(p.position[i][0] - x_) <= half_ &&
          p.position[i][1] < ys_.front())
        floor = std::max(floor, p.position[i][1] + 0.5 * l0_);
    if (floor != std::numeric_limits<double>::lowest() && ys_.front() - floor > gap) return {0.0};
    std::size_t top = 0;
    while (top + 1 < ys_.size() && ys_[top + 1] - ys_[top] <= gap) ++top;
    return {ys_[top] + 0.5 * l0_};
  }

 private:
  double x_, half_, l0_;
  bool highest_;
  mutable std::vector<double> ys_;  // the strip's fluid heights, kept between samples
};

/// V = (fluid particles in the region) × the volume of one particle as generated, `cell`
/// (l0^d, or a h of particles.packing = "hexagonal")  [m² per unit width in 2D; with
/// output.width = b, V b in m³ follows].
template <int Dim>
class VolumeProbe : public Probe<Dim> {
 public:
  VolumeProbe(const ProbeConfig& c, double cell, double width)
      : Probe<Dim>(c.name), config_(c), cell_(cell), width_(width) {}
  std::vector<std::string> columns() const override {
    std::vector<std::string> cols{Dim == 2 ? "V [m^2]" : "V [m^3]"};
    if (width_ > 0.0) cols.emplace_back("V [m^3]");
    return cols;
  }
  std::vector<double> sample(const Particles<Dim>& p) const override {
    std::size_t n = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      n += p.kind[i] == Kind::fluid && inRegion<Dim>(config_, p.position[i]);
    std::vector<double> out{static_cast<double>(n) * cell_};
    appendOverWidth(out, width_);
    return out;
  }

 private:
  ProbeConfig config_;
  double cell_;
  double width_;
};

/// Surge front: largest fluid x + l0/2 (the leading particle's outer edge).
template <int Dim>
class FrontProbe : public Probe<Dim> {
 public:
  FrontProbe(const ProbeConfig& c, double l0) : Probe<Dim>(c.name), l0_(l0) {}
  std::vector<std::string> columns() const override { return {"x [m]"}; }
  std::vector<double> sample(const Particles<Dim>& p) const override {
    double front = std::numeric_limits<double>::lowest();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.kind[i] == Kind::fluid) front = std::max(front, p.position[i][0]);
    return {front == std::numeric_limits<double>::lowest() ? 0.0 : front + 0.5 * l0_};
  }

 private:
  double l0_;
};

}  // namespace

template <int Dim>
std::unique_ptr<Probe<Dim>> createProbe(const ProbeConfig& c, const CaseConfig& run_case) {
  const double l0 = run_case.particles.spacing;
  if (c.type == "force") {
    const int b = run_case.bodyIndex(c.body);
    if (b >= 0) return std::make_unique<ForceProbe<Dim>>(c, b, sectionWidth<Dim>(run_case));
    throw std::invalid_argument("probe \"" + c.name + "\": no body named \"" + c.body + "\"");
  }
  if (c.type == "pressure") return std::make_unique<PressureProbe<Dim>>(c, l0);
  if (c.type == "elevation") return std::make_unique<ElevationProbe<Dim>>(c, l0);
  if (c.type == "volume") {
    const RowLattice lattice = fluidLattice(run_case);
    const double cell = Dim == 2 ? lattice.a * lattice.h : std::pow(l0, Dim);
    return std::make_unique<VolumeProbe<Dim>>(c, cell, sectionWidth<Dim>(run_case));
  }
  if (c.type == "front") return std::make_unique<FrontProbe<Dim>>(c, l0);
  throw std::invalid_argument("probe \"" + c.name + "\": unknown type \"" + c.type +
                              "\": valid types are \"force\", \"pressure\", \"elevation\", "
                              "\"volume\", \"front\"");
}

namespace {

std::string mm(double metres) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g mm", metres * 1e3);
  return buf;
}

std::string span(const Point2& lo, const Point2& hi) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "x %.4g..%.4g, y %.4g..%.4g m", lo[0], hi[0], lo[1], hi[1]);
  return buf;
}

std::string at(const Point2& x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g)", x[0], x[1]);
  return buf;
}

bool overlaps(const Point2& lo, const Point2& hi, const BuiltBounds<2>& box) {
  return lo[0] <= box.max[0] && hi[0] >= box.min[0] && lo[1] <= box.max[1] && hi[1] >= box.min[1];
}

}  // namespace

template <int Dim>
void checkProbesCanMeasure(const CaseConfig& config, const Particles<Dim>& p,
                           const BuiltBounds<Dim>& guard) {
  static_assert(Dim == 2, "the probes' points and regions are 2D (3D: issue 44)");
  const double l0 = config.particles.spacing;
  const std::string file = config.sourceName();
  const std::string outside =
      " lies outside the domain (" + span(guard.min, guard.max) +
      (config.domain.has_bounds ? ", [domain]"
                                : ", the initial particles' box padded by half its size") +
      "), where no fluid stays: a particle that leaves it is removed";
  for (const ProbeConfig& c : config.probes) {
    auto refuse = [&](const std::string& why) {
      throw CaseError(file, c.line, "probe \"" + c.name + "\" would read 0 all run: " + why);
    };
    if (c.type == "force") {
      const int body = config.bodyIndex(c.body);
      Point2 lo{1e300, 1e300}, hi{-1e300, -1e300};
      std::size_t walls = 0, inside = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.kind[i] != Kind::wall || p.body[i] != body) continue;
        ++walls;
        inside += inRegion<2>(c, p.position[i]);
        for (int d = 0; d < 2; ++d) {
          lo[d] = std::min(lo[d], p.position[i][d]);
          hi[d] = std::max(hi[d], p.position[i][d]);
        }
      }
      if (walls == 0) refuse("body \"" + c.body + "\" has no wall particle");
      if (inside == 0) {
        refuse("its region (" + span(c.region_min, c.region_max) + ") holds none of the " +
               std::to_string(walls) + " wall particles of body \"" + c.body + "\", which lie at " +
               span(lo, hi) + "; move the region onto them or leave it out (the whole body)");
      }
    } else if (c.type == "pressure") {
      const double radius = c.radius * l0;
      const Vec<2> point(c.point[0], c.point[1]);
      double nearest = std::numeric_limits<double>::infinity();
      Point2 where{0.0, 0.0};
      for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.kind[i] != Kind::wall) continue;
        const double d = (p.position[i] - point).norm();
        if (d < nearest) {
          nearest = d;
          where = {p.position[i][0], p.position[i][1]};
        }
      }
      const std::string no_wall =
          "none lies within its radius " + mm(radius) + " of the point " + at(c.point) +
          (std::isfinite(nearest)
               ? "; the nearest is at " + at(where) + ", " + mm(nearest) + " away"
               : std::string("; the case has no wall particle"));
      const Body* solid = nullptr;  // a body the point lies in, behind its wall particles
      for (const Body& b : config.bodies) {
        for (const Shape& shape : b.shapes) {
          if (shapeContains(shape, c.point[0], c.point[1], l0, config.particles.wall_layers)) {
            solid = &b;
          }
        }
      }
      const Point2 lo{c.point[0] - radius, c.point[1] - radius};
      const Point2 hi{c.point[0] + radius, c.point[1] + radius};
      if (c.from == "wall" && !(nearest < radius)) {
        refuse("it averages wall particles (from = \"wall\") and " + no_wall +
               ": move the point onto a wall face, or average the fluid (from = \"all\")");
      } else if (c.from != "wall" && !overlaps(lo, hi, guard)) {
        refuse("the point " + at(c.point) + outside);
      } else if (c.from != "wall" && solid && !(nearest < radius)) {
        refuse("the point lies inside body \"" + solid->name +
               "\", behind its wall particles, where no fluid goes, and of those " + no_wall +
               ": move the point into the fluid or onto the body's face");
      }
    } else if (c.type == "elevation") {
      const double half = c.width * l0;
      if (c.x + half < guard.min[0] || c.x - half > guard.max[0]) {
        char x[32];
        std::snprintf(x, sizeof x, "%.4g", c.x);
        refuse("the line x = " + std::string(x) + " m" + outside);
      }
    } else if (c.type == "volume") {
      if (!overlaps(c.region_min, c.region_max, guard)) {
        refuse("its region (" + span(c.region_min, c.region_max) + ")" + outside);
      }
    }
  }
}

std::string silentProbeHint(const ProbeConfig& c) {
  char num[32];
  if (c.type == "force")
    return "no fluid pressed on body \"" + c.body + "\"" +
           (c.has_region ? " within its region (" + span(c.region_min, c.region_max) + ")" : "");
  if (c.type == "pressure") {
    std::snprintf(num, sizeof num, "%.3g", c.radius);
    return "no " + std::string(c.from == "all" ? "particle" : c.from + " particle") +
           " within its radius " + num + " l0 of the point " + at(c.point) + " carried a pressure";
  }
  if (c.type == "elevation") {
    std::snprintf(num, sizeof num, "%.4g", c.x);
    return "no fluid came within its strip around the line x = " + std::string(num) + " m";
  }
  if (c.type == "volume")
    return "no fluid entered its region (" + span(c.region_min, c.region_max) + ")";
  return "no fluid was left";
}

template std::unique_ptr<Probe<2>> createProbe<2>(const ProbeConfig&, const CaseConfig&);
template void checkProbesCanMeasure<2>(const CaseConfig&, const Particles<2>&,
                                       const BuiltBounds<2>&);
template std::unique_ptr<Probe<3>> createProbe<3>(const ProbeConfig&, const CaseConfig&);

}  // namespace greenmps
