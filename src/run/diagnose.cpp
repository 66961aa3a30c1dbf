#include "run/diagnose.hpp"

#include <cmath>
#include <limits>
#include <sstream>

namespace greenmps {

namespace {

const char* kindName(Kind k) {
  switch (k) {
    case Kind::fluid:
      return "fluid";
    case Kind::wall:
      return "wall";
    case Kind::dummy:
      return "dummy";
  }
  return "?";
}

template <int Dim>
void writePosition(std::ostringstream& s, const Vec<Dim>& x) {
  s << '(';
  for (int d = 0; d < Dim; ++d) s << (d ? ", " : "") << x[d];
  s << ')';
}

}  // namespace

template <int Dim>
std::size_t fastestFluid(const Particles<Dim>& p) {
  // By |u|², and by the largest component when |u|² overflows (then it names the particle
  // whose speed is out of range, which the |u|² ranking cannot tell apart).
  std::size_t best = p.size(), best_component = p.size();
  double fastest = -1.0, fastest_component = -1.0;
  bool overflow = false;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind[i] != Kind::fluid) continue;
    const double u2 = p.velocity[i].squaredNorm();
    const double c = p.velocity[i].cwiseAbs().maxCoeff();
    overflow = overflow || (std::isinf(u2) && std::isfinite(c));
    if (u2 > fastest) {
      fastest = u2;
      best = i;
    }
    if (c > fastest_component) {
      fastest_component = c;
      best_component = i;
    }
  }
  return overflow ? best_component : best;
}

template <int Dim>
std::string describeParticle(const Particles<Dim>& p, std::size_t i, double l0, double pnd0) {
  std::ostringstream s;
  s.precision(4);
  s << "particle id " << p.id[i] << " at ";
  writePosition<Dim>(s, p.position[i]);
  s << " m, |u| = " << p.velocity[i].norm() << " m/s, p = " << p.pressure[i] << " Pa";
  if (pnd0 > 0.0 && i < p.pnd.size()) s << ", pnd/pnd0 = " << p.pnd[i] / pnd0;
  std::size_t nearest = p.size();
  double r2min = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < p.size(); ++j) {
    if (j == i) continue;
    const double r2 = (p.position[j] - p.position[i]).squaredNorm();
    if (r2 < r2min) {
      r2min = r2;
      nearest = j;
    }
  }
  if (nearest < p.size())
    s << ", nearest: id " << p.id[nearest] << " (" << kindName(p.kind[nearest]) << ") at "
      << std::sqrt(r2min) / l0 << " l0";
  return s.str();
}

template <int Dim>
std::string describeNonFinite(const Particles<Dim>& p, const std::vector<Vec<Dim>>& start) {
  std::size_t bad = 0, first = p.size();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind[i] != Kind::fluid) continue;
    if (p.position[i].allFinite() && p.velocity[i].allFinite() && std::isfinite(p.pressure[i]))
      continue;
    if (bad++ == 0) first = i;
  }
  std::ostringstream s;
  s.precision(6);
  if (first == p.size()) {
    first = fastestFluid(p);
    if (first == p.size()) return "no fluid particle left";
    s << "the speed overflows; fastest ";
  }
  const auto& x = p.position[first];
  s << "fluid particle id " << p.id[first] << " at ";
  writePosition<Dim>(s, x);
  const auto id = static_cast<std::size_t>(p.id[first]);
  if (!x.allFinite() && id < start.size()) {
    s << " (at ";
    writePosition<Dim>(s, start[id]);
    s << " at the start of the step)";
  }
  s << ", u = ";
  writePosition<Dim>(s, p.velocity[first]);
  s << " m/s, p = " << p.pressure[first] << " Pa";
  if (bad > 1) s << "; " << bad << " fluid particles non-finite in all";
  return s.str();
}

template std::size_t fastestFluid<2>(const Particles<2>&);
template std::size_t fastestFluid<3>(const Particles<3>&);
template std::string describeParticle<2>(const Particles<2>&, std::size_t, double, double);
template std::string describeParticle<3>(const Particles<3>&, std::size_t, double, double);
template std::string describeNonFinite<2>(const Particles<2>&, const std::vector<Vec<2>>&);
template std::string describeNonFinite<3>(const Particles<3>&, const std::vector<Vec<3>>&);

}  // namespace greenmps
