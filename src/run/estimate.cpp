// What a case will cost, estimated from the case alone before any particle is built.
#include "run/estimate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "case/case_error.hpp"

namespace greenmps {

namespace {

struct ShapeMeasure {
  double area = 0.0, perimeter = 0.0;  // of the solid or fluid region [m², m]
  double lo[2] = {0.0, 0.0}, hi[2] = {0.0, 0.0};
};

ShapeMeasure measure(const Shape& s) {
  ShapeMeasure m;
  if (s.kind == "polygon") {
    m.lo[0] = m.hi[0] = s.points.front()[0];
    m.lo[1] = m.hi[1] = s.points.front()[1];
    double twice = 0.0;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      const Point2& a = s.points[i];
      const Point2& b = s.points[(i + 1) % s.points.size()];
      twice += a[0] * b[1] - b[0] * a[1];
      m.perimeter += std::hypot(b[0] - a[0], b[1] - a[1]);
      for (int d = 0; d < 2; ++d) {
        m.lo[d] = std::min(m.lo[d], a[d]);
        m.hi[d] = std::max(m.hi[d], a[d]);
      }
    }
    m.area = 0.5 * std::abs(twice);
    return m;
  }
  const double w = s.max[0] - s.min[0], h = s.max[1] - s.min[1];
  for (int d = 0; d < 2; ++d) {
    m.lo[d] = s.min[d];
    m.hi[d] = s.max[d];
  }
  if (s.kind == "tank") {
    m.area = std::numeric_limits<double>::infinity();  // solid all around: only layers count
    m.perimeter = w + 2.0 * h;
  } else {
    m.area = w * h;
    m.perimeter = 2.0 * (w + h);
  }
  return m;
}

}  // namespace

ResourceEstimate estimateResources(const CaseConfig& config) {
  ResourceEstimate e;
  const double l0 = config.particles.spacing;
  const double layers = config.particles.wall_layers;
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  double largest = -1.0;
  auto account = [&](double n, const ShapeMeasure& m, const std::string& what, int line) {
    e.particles += n;
    for (int d = 0; d < 2; ++d) {
      lo[d] = std::min(lo[d], m.lo[d]);
      hi[d] = std::max(hi[d], m.hi[d]);
    }
    if (n > largest) {
      largest = n;
      e.largest_particles = n;
      e.largest = what;
      e.largest_line = line;
    }
  };
  for (const FluidRegion& f : config.fluids) {
    const ShapeMeasure m = measure(f.shape);
    account(m.area / (l0 * l0), m, "fluid \"" + f.name + "\"", f.line);
  }
  for (const Body& b : config.bodies) {
    for (const Shape& s : b.shapes) {
      // Wall + dummy layers along the wetted outline (both faces of a thin body), never more
      // than the shape holds, plus the corners.
      const ShapeMeasure m = measure(s);
      const double n =
          std::min(m.area / (l0 * l0), 2.0 * m.perimeter * layers / l0) + 4.0 * layers * layers;
      account(n, m, "body \"" + b.name + "\"", s.line > 0 ? s.line : b.line);
    }
  }
  const double pad = (layers + 1.0) * l0;
  e.lattice_nodes = (hi[0] - lo[0] + 2.0 * pad) / l0 * ((hi[1] - lo[1] + 2.0 * pad) / l0);
  e.bytes = e.particles * kBytesPerParticle + e.lattice_nodes * kBytesPerLatticeNode;
  e.steps = std::ceil(config.time.end / config.time.step - 1e-9) +
            static_cast<double>(config.settleSteps());  // settling before t = 0 too
  e.seconds_per_thread = e.particles * e.steps / kParticleStepsPerThreadSecond;
  return e;
}

double physicalMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  for (std::string line; std::getline(in, line);) {
    double kib = 0.0;
    if (std::sscanf(line.c_str(), "MemTotal: %lf kB", &kib) == 1) return kib * 1024.0;
  }
  return 0.0;
}

void refuseOverMemory(const CaseConfig& config, const ResourceEstimate& e, double limit_bytes,
                      const std::string& limit_source) {
  if (!(e.bytes > limit_bytes) && std::isfinite(e.bytes)) return;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "the case needs about %.3g particles (%s alone %.3g) at particles.spacing = %g m: "
                "about %.3g GB, more than the memory limit of %.3g GB (%s); use a coarser "
                "spacing or a smaller region, or pass --max-memory GB or --force",
                e.particles, e.largest.c_str(), e.largest_particles, config.particles.spacing,
                e.bytes * 1e-9, limit_bytes * 1e-9, limit_source.c_str());
  throw CaseError(config.source_file, e.largest_line, buf);
}

}  // namespace greenmps
