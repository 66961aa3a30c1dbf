// caseToToml: the case as run, every key with defaults filled in, in schema order.
// Written by hand rather than by toml++'s formatter, which sorts keys alphabetically and (as
// built for Debian) prints doubles with 17 digits (0.0018749999999999999); std::to_chars gives
// the shortest text that reads back exactly.
#include "case/case_writer.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "case/toml_reader.hpp"

namespace greenmps {

std::string tomlString(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(ch));
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

namespace {

std::string str(std::string_view s) {
  return tomlString(s);
}

/// A TOML float that reads back as exactly `v`.
std::string num(double v) {
  std::string s = toml_reader::formatNumber(v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string point(const Point2& p) {
  return "[" + num(p[0]) + ", " + num(p[1]) + "]";
}

std::string rectangle(const Point2& min, const Point2& max) {
  return "{ min = " + point(min) + ", max = " + point(max) + " }";
}

/// The value of a shape key: a rectangle for "box"/"tank", the point list for "polygon".
std::string shapeValue(const Shape& s) {
  if (s.kind != "polygon") return rectangle(s.min, s.max);
  std::string out = "[";
  for (std::size_t i = 0; i < s.points.size(); ++i) out += (i ? ", " : "") + point(s.points[i]);
  return out + "]";
}

// surface_band and ppe_laplacian, like [settle], are written only when on: an earlier run
// folder, written before the keys existed, reads as the same case.
void writeMethod(std::ostream& os, const Method& m) {
  os << "[method]\n"
     << "re_small = " << num(m.re_small) << "\n"
     << "re_large = " << num(m.re_large) << "\n"
     << "pressure_gradient = " << str(nameOf(m.pressure_gradient)) << "\n"
     << "source_pnd = " << str(nameOf(m.source_pnd)) << "\n"
     << "source_velocity = " << str(nameOf(m.source_velocity)) << "\n"
     << "compressibility = " << num(m.compressibility) << "\n"
     << "disturbance_speed = " << num(m.disturbance_speed) << "\n"
     << "surface_beta = " << num(m.surface_beta) << "\n"
     << "surface_delta = " << num(m.surface_delta) << "\n"
     << "wall_surface = " << str(nameOf(m.wall_surface)) << "\n"
     << "surface_hysteresis = " << num(m.surface_hysteresis) << "\n"
     << (m.surface_band > 0.0 ? "surface_band = " + num(m.surface_band) + "\n" : "")
     << (m.ppe_laplacian != PpeLaplacian::standard
             ? "ppe_laplacian = " + str(nameOf(m.ppe_laplacian)) + "\n"
             : "")
     << "negative_pressure = " << str(nameOf(m.negative_pressure)) << "\n"
     << "dummy_in_gradient = " << str(nameOf(m.dummy_in_gradient)) << "\n"
     << "shifting = " << str(nameOf(m.shifting)) << "\n"
     << "shifting_coefficient = " << num(m.shifting_coefficient) << "\n"
     << "collision = " << str(nameOf(m.collision)) << "\n"
     << "collision_distance = " << num(m.collision_distance) << "\n"
     << "collision_restitution = " << num(m.collision_restitution) << "\n"
     << "ppe_tolerance = " << num(m.ppe_tolerance) << "\n"
     << "ppe_initial_guess = " << str(nameOf(m.ppe_initial_guess)) << "\n"
     << "ppe_max_iterations = " << m.ppe_max_iterations << "\n"
     << "ppe_max_failures = " << m.ppe_max_failures << "\n"
     << "ppe_preconditioner = " << str(nameOf(m.ppe_preconditioner)) << "\n"
     << "ppe_coarse_size = " << num(m.ppe_coarse_size) << "\n"
     << "ppe_coarse_reuse = " << m.ppe_coarse_reuse << "\n"
     << "neighbor_skin = " << num(m.neighbor_skin) << "\n"
     << "particle_order = " << str(nameOf(m.particle_order)) << "\n\n";
}

void writeProbe(std::ostream& os, const ProbeConfig& p) {
  os << "[[probe]]\n"
     << "name = " << str(p.name) << "\n"
     << "type = " << str(p.type) << "\n";
  if (p.type == "force") os << "body = " << str(p.body) << "\n";
  if (p.type == "pressure") {
    os << "point = " << point(p.point) << "\n"
       << "from = " << str(p.from) << "\n"
       << "radius = " << num(p.radius) << "\n";
  }
  if (p.type == "elevation") {
    os << "x = " << num(p.x) << "\nwidth = " << num(p.width) << "\n"
       << "measure = " << str(p.measure) << "\n";
  }
  if ((p.type == "force" && p.has_region) || p.type == "volume") {
    os << "region = " << rectangle(p.region_min, p.region_max) << "\n";
  }
  os << "\n";
}

}  // namespace

std::vector<std::string> methodChanges(const Method& method) {
  auto lines = [](const Method& m) {
    std::ostringstream os;
    writeMethod(os, m);
    std::vector<std::string> out;
    std::istringstream in(os.str());
    for (std::string line; std::getline(in, line);)
      if (!line.empty() && line.front() != '[') out.push_back(line);
    return out;
  };
  const std::vector<std::string> defaults = lines(Method{});
  std::vector<std::string> changed;
  for (const std::string& line : lines(method))
    if (std::find(defaults.begin(), defaults.end(), line) == defaults.end())
      changed.push_back(line);
  return changed;
}

std::string caseToToml(const CaseConfig& c) {
  std::ostringstream os;
  os << "# greenmps case as run: every key, defaults filled in (docs/case-format.md)\n\n"
     << "[case]\n"
     << "name = " << str(c.name) << "\n"
     << "description = " << str(c.description) << "\n\n"
     << "[particles]\n"
     << "spacing = " << num(c.particles.spacing) << "\n"
     << "wall_layers = " << c.particles.wall_layers << "\n"
     << "jitter = " << num(c.particles.jitter) << "\n"
     << "jitter_seed = " << c.particles.jitter_seed << "\n"
     << "packing = " << str(c.particles.packing) << "\n\n"
     << "[time]\n"
     << "step = " << num(c.time.step) << "\n"
     << "end = " << num(c.time.end) << "\n"
     << "output_interval = " << num(c.time.output_interval) << "\n"
     << "snapshot_interval = " << num(c.time.snapshot_interval) << "\n"
     << "courant_max = " << num(c.time.courant_max) << "\n"
     << "courant_action = " << str(c.time.courant_action) << "\n"
     << "step_min = " << num(c.time.step_min) << "\n"
     << "checkpoint_interval = " << num(c.time.checkpoint_interval) << "\n"
     << "checkpoint_wall_interval = " << num(c.time.checkpoint_wall_interval) << "\n\n"
     << "[physics]\n"
     << "density = " << num(c.physics.density) << "\n"
     << "kinematic_viscosity = " << num(c.physics.kinematic_viscosity) << "\n"
     << "gravity = " << point(c.physics.gravity) << "\n"
     << "gravity_ramp = " << num(c.physics.gravity_ramp) << "\n\n";
  // Written only when on: a case without settling reads as it did before [settle] existed,
  // so the run folders, checkpoints and study members of earlier versions stay the same case.
  if (c.settle.time > 0.0) {
    os << "[settle]\n"
       << "time = " << num(c.settle.time) << "\n"
       << "damping_time = " << num(c.settle.damping_time) << "\n"
       << (c.settle.free_time > 0.0 ? "free_time = " + num(c.settle.free_time) + "\n" : "") << "\n";
  }
  writeMethod(os, c.method);
  os << "[domain]\n";
  if (c.domain.has_bounds) {
    os << "min = " << point(c.domain.min) << "\nmax = " << point(c.domain.max) << "\n";
  }
  os << "max_outside_fraction = " << num(c.domain.max_outside_fraction) << "\n\n"
     << "[output]\n"
     << "vtk = " << (c.output.vtk ? "true" : "false") << "\n"
     << "log_every_step = " << (c.output.log_every_step ? "true" : "false") << "\n"
     << "width = " << num(c.output.width) << "\n\n";
  os << elementsToToml(c.fluids, c.bodies, c.probes);
  return os.str();
}

std::string elementsToToml(const std::vector<FluidRegion>& fluids, const std::vector<Body>& bodies,
                           const std::vector<ProbeConfig>& probes) {
  std::ostringstream os;
  for (const FluidRegion& f : fluids) {
    os << "[[fluid]]\n"
       << "name = " << str(f.name) << "\n"
       << "velocity = " << point(f.velocity) << "\n"
       << f.shape.kind << " = " << shapeValue(f.shape) << "\n\n";
  }
  for (const Body& b : bodies) {
    os << "[[body]]\nname = " << str(b.name) << "\n";
    if (b.shapes.size() == 1) {
      os << b.shapes[0].kind << " = " << shapeValue(b.shapes[0]) << "\n\n";
      continue;
    }
    os << "shapes = [\n";
    for (const Shape& s : b.shapes) os << "  { " << s.kind << " = " << shapeValue(s) << " },\n";
    os << "]\n\n";
  }
  for (const ProbeConfig& p : probes) writeProbe(os, p);
  return os.str();
}

std::string caseIdentityText(const CaseConfig& config) {
  CaseConfig c = config;
  c.description.clear();
  return caseToToml(c);
}

}  // namespace greenmps
