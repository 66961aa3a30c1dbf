// VTU snapshots (raw appended binary) and their .pvd index: hand-written, a few dozen lines,
// no VTK dependency in the core, and the fastest format ParaView reads.
#include "run/vtu.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "run/atomic_file.hpp"

namespace greenmps {

namespace {

namespace fs = std::filesystem;

// The VTU header declares byte_order="LittleEndian" and the arrays are copied as they lie in
// memory.
static_assert(std::endian::native == std::endian::little, "VTU writer assumes little-endian");

std::string formatNumber(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

std::string xmlEscape(const std::string& s) {
  std::string r;
  r.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        r += "&amp;";
        break;
      case '<':
        r += "&lt;";
        break;
      case '>':
        r += "&gt;";
        break;
      case '"':
        r += "&quot;";
        break;
      case '\'':
        r += "&apos;";
        break;
      default:
        r += c;
    }
  }
  return r;
}

std::string xmlUnescape(const std::string& s) {
  static const std::pair<const char*, char> kEntities[] = {
      {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
  std::string r;
  r.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    bool matched = false;
    if (s[i] == '&') {
      for (const auto& [entity, c] : kEntities) {
        const std::size_t len = std::strlen(entity);
        if (s.compare(i, len, entity) == 0) {
          r += c;
          i += len;
          matched = true;
          break;
        }
      }
    }
    if (!matched) r += s[i++];
  }
  return r;
}

/// The value of attribute `name` in one XML start tag, or "" when it has none.
std::string attributeOf(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const std::size_t at = tag.find(key);
  if (at == std::string::npos) return {};
  const std::size_t begin = at + key.size();
  const std::size_t end = tag.find('"', begin);
  return end == std::string::npos ? std::string{} : tag.substr(begin, end - begin);
}

/// One appended array: its XML attributes and its raw bytes.
struct AppendedArray {
  std::string type;  // VTK type name: Float64, Int64, Int32, UInt8
  std::string name;
  int components;
  std::string bytes;
};

template <class T>
std::string rawBytes(const std::vector<T>& v) {
  std::string s(v.size() * sizeof(T), '\0');
  if (!v.empty()) std::memcpy(s.data(), v.data(), s.size());
  return s;
}

/// Pads a Dim-vector field to 3 components (z = 0 in 2D), as VTK points and vectors require.
template <int Dim>
std::string threeComponents(const std::vector<Vec<Dim>>& v) {
  std::vector<double> xyz(3 * v.size(), 0.0);
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int d = 0; d < Dim; ++d) xyz[3 * i + d] = v[i][d];
  return rawBytes(xyz);
}

void writeDataArrayTag(std::ostream& out, const AppendedArray& a, std::uint64_t offset,
                       const char* indent, bool tuples_attribute = false) {
  out << indent << "<DataArray type=\"" << a.type << "\" Name=\"" << a.name << "\"";
  if (a.components > 1) out << " NumberOfComponents=\"" << a.components << "\"";
  if (tuples_attribute) out << " NumberOfTuples=\"1\"";
  out << " format=\"appended\" offset=\"" << offset << "\"/>\n";
}

}  // namespace

template <int Dim>
void writeVtu(const std::filesystem::path& path, const Particles<Dim>& particles, double time) {
  static_assert(Dim == 2 || Dim == 3);
  const std::size_t n = particles.size();
  const auto check = [&](std::size_t size, const char* field) {
    if (size != n)
      throw std::invalid_argument(path.string() + ": particle field \"" + field + "\" has " +
                                  std::to_string(size) + " entries, position has " +
                                  std::to_string(n));
  };
  check(particles.velocity.size(), "velocity");
  check(particles.pressure.size(), "pressure");
  check(particles.pnd.size(), "pnd");
  check(particles.kind.size(), "kind");
  check(particles.surface.size(), "surface");
  check(particles.body.size(), "body");
  check(particles.id.size(), "id");

  std::vector<std::uint8_t> kind(n);
  for (std::size_t i = 0; i < n; ++i) kind[i] = static_cast<std::uint8_t>(particles.kind[i]);
  std::vector<std::int64_t> connectivity(n), offsets(n);
  for (std::size_t i = 0; i < n; ++i) {
    connectivity[i] = static_cast<std::int64_t>(i);
    offsets[i] = static_cast<std::int64_t>(i + 1);
  }
  constexpr std::uint8_t kVtkVertex = 1;
  const std::vector<std::uint8_t> types(n, kVtkVertex);

  // Order in the appended block; the XML below refers to them by index.
  const std::vector<AppendedArray> arrays = {
      {"Float64", "TimeValue", 1, rawBytes(std::vector<double>{time})},
      {"Float64", "velocity", 3, threeComponents<Dim>(particles.velocity)},
      {"Float64", "pressure", 1, rawBytes(particles.pressure)},
      {"Float64", "pnd", 1, rawBytes(particles.pnd)},
      {"UInt8", "kind", 1, rawBytes(kind)},
      {"UInt8", "surface", 1, rawBytes(particles.surface)},
      {"Int32", "body", 1, rawBytes(particles.body)},
      {"Int32", "id", 1, rawBytes(particles.id)},
      {"Float64", "Points", 3, threeComponents<Dim>(particles.position)},
      {"Int64", "connectivity", 1, rawBytes(connectivity)},
      {"Int64", "offsets", 1, rawBytes(offsets)},
      {"UInt8", "types", 1, rawBytes(types)},
  };
  std::vector<std::uint64_t> offset(arrays.size());
  std::uint64_t next = 0;
  for (std::size_t k = 0; k < arrays.size(); ++k) {
    offset[k] = next;
    next += sizeof(std::uint64_t) + arrays[k].bytes.size();
  }

  writeAtomically(path, [&](std::ostream& out) {
    out << "<?xml version=\"1.0\"?>\n"
           "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
           "header_type=\"UInt64\">\n"
           "  <UnstructuredGrid>\n"
           "    <FieldData>\n";
    writeDataArrayTag(out, arrays[0], offset[0], "      ", true);
    out << "    </FieldData>\n"
        << "    <Piece NumberOfPoints=\"" << n << "\" NumberOfCells=\"" << n << "\">\n"
        << "      <PointData Scalars=\"pressure\" Vectors=\"velocity\">\n";
    for (std::size_t k = 1; k <= 7; ++k) writeDataArrayTag(out, arrays[k], offset[k], "        ");
    out << "      </PointData>\n"
           "      <Points>\n";
    writeDataArrayTag(out, arrays[8], offset[8], "        ");
    out << "      </Points>\n"
           "      <Cells>\n";
    for (std::size_t k = 9; k <= 11; ++k) writeDataArrayTag(out, arrays[k], offset[k], "        ");
    out << "      </Cells>\n"
           "    </Piece>\n"
           "  </UnstructuredGrid>\n"
           "  <AppendedData encoding=\"raw\">\n"
           "   _";
    for (const AppendedArray& a : arrays) {
      const std::uint64_t size = a.bytes.size();
      out.write(reinterpret_cast<const char*>(&size), sizeof size);
      out.write(a.bytes.data(), static_cast<std::streamsize>(a.bytes.size()));
    }
    out << "\n  </AppendedData>\n"
           "</VTKFile>\n";
  });
}

template void writeVtu<2>(const std::filesystem::path&, const Particles<2>&, double);
template void writeVtu<3>(const std::filesystem::path&, const Particles<3>&, double);

// ---------------------------------------------------------------------------------------------

void PvdIndex::add(double time, const std::string& file) {
  // Rewriting a snapshot (same file) replaces its entry instead of listing it twice.
  const auto same = std::find_if(entries_.begin(), entries_.end(),
                                 [&](const auto& e) { return e.second == file; });
  if (same != entries_.end())
    same->first = time;
  else
    entries_.emplace_back(time, file);
  write();
}

void PvdIndex::truncateAfter(double time) {
  // A resumed run starts with a fresh PvdIndex: pick up the entries of the index on disk.
  if (entries_.empty() && fs::exists(path_)) {
    std::ifstream in(path_);
    std::stringstream text;
    text << in.rdbuf();
    const std::string s = text.str();
    for (std::size_t at = s.find("<DataSet"); at != std::string::npos;
         at = s.find("<DataSet", at + 1)) {
      const std::string tag = s.substr(at, s.find('>', at) - at);
      entries_.emplace_back(std::strtod(attributeOf(tag, "timestep").c_str(), nullptr),
                            xmlUnescape(attributeOf(tag, "file")));
    }
  }
  // Times on disk carry 10 significant digits: a relative tolerance of 1e-9 keeps the snapshot
  // written at exactly `time` whose printed value was rounded up.
  const double limit = time + 1e-9 * std::abs(time);
  std::erase_if(entries_, [&](const auto& e) { return e.first > limit; });
  write();
}

void PvdIndex::write() const {
  writeAtomically(path_, [&](std::ostream& out) {
    out << "<?xml version=\"1.0\"?>\n"
           "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\" "
           "header_type=\"UInt64\">\n"
           "  <Collection>\n";
    for (const auto& [time, file] : entries_)
      out << "    <DataSet timestep=\"" << formatNumber(time) << "\" group=\"\" part=\"0\" file=\""
          << xmlEscape(file) << "\"/>\n";
    out << "  </Collection>\n"
           "</VTKFile>\n";
  });
}

}  // namespace greenmps
