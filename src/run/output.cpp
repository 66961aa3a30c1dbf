// Run-folder writers: VTU snapshots (raw appended binary) with a .pvd index, CSV series and
// provenance.json. Every whole-file writer goes through writeAtomically() (temporary + rename).
#include "run/output.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "case/case_config.hpp"
#include "version.hpp"

namespace greenmps {

namespace {

namespace fs = std::filesystem;

// The VTU header declares byte_order="LittleEndian" and the arrays are copied as they lie in
// memory.
static_assert(std::endian::native == std::endian::little, "VTU writer assumes little-endian");

std::string errnoText() {
  return std::strerror(errno);
}

/// Writes `path` through `fill` into "path.tmp", then renames it over `path`, so that a reader
/// (or a crash) never sees a half-written file.
void writeAtomically(const fs::path& path, const std::function<void(std::ostream&)>& fill) {
  fs::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp.string() + ": cannot open for writing: " + errnoText());
    fill(out);
    out.flush();
    if (!out) {
      std::error_code ignored;
      fs::remove(tmp, ignored);
      throw std::runtime_error(tmp.string() + ": write failed: " + errnoText());
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw std::runtime_error(path.string() + ": cannot rename from " + tmp.string() + ": " +
                             ec.message());
  }
}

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

// ---------------------------------------------------------------------------------------------

SeriesWriter::SeriesWriter(const std::filesystem::path& path,
                           const std::vector<std::string>& columns)
    : columns_(columns.size()), path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error(path.string() + ": cannot open for writing: " + errnoText());
  std::string header = "time [s]";
  for (const std::string& c : columns) header += "," + c;
  header += "\n";
  if (std::fputs(header.c_str(), file_) < 0 || std::fflush(file_) != 0) {
    const std::string why = errnoText();
    std::fclose(file_);
    file_ = nullptr;
    throw std::runtime_error(path.string() + ": write failed: " + why);
  }
}

SeriesWriter::~SeriesWriter() {
  if (file_) std::fclose(file_);
}

SeriesWriter::SeriesWriter(SeriesWriter&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)),
      columns_(other.columns_),
      path_(std::move(other.path_)) {}

SeriesReadback readBackSeries(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open for reading: " + errnoText());
  SeriesReadback r;
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    ++r.rows;
    const char* c = line.c_str();
    char* end = nullptr;
    r.last_time = std::strtod(c, &end);
    for (c = end; *c == ','; c = end) {
      if (std::strtod(c + 1, &end) != 0.0) r.all_zero = false;
      if (end == c + 1) break;  // not a number: stop at it
    }
  }
  return r;
}

void SeriesWriter::write(double time, const std::vector<double>& values) {
  if (!file_) throw std::logic_error("SeriesWriter::write on a moved-from writer");
  if (values.size() != columns_)
    throw std::invalid_argument("SeriesWriter::write: " + std::to_string(values.size()) +
                                " values for " + std::to_string(columns_) + " columns");
  std::string row = formatNumber(time);
  for (double v : values) row += "," + formatNumber(v);
  row += "\n";
  if (std::fputs(row.c_str(), file_) < 0 || std::fflush(file_) != 0)
    throw std::runtime_error(path_.string() + ": write failed: " + errnoText());
}

// ---------------------------------------------------------------------------------------------

void writeProvenance(const std::filesystem::path& path, const Provenance& p) {
  nlohmann::ordered_json j;
  j["version"] = kVersion;
  j["git_commit"] = kGitCommit;
  j["compiler"] = kCompiler;
  j["build_type"] = kBuildType;
  j["status"] = p.status;
  j["reason"] = p.reason;
  j["case_file"] = p.case_file;
  j["case_name"] = p.case_name;
  j["command_line"] = p.command_line;
  j["threads"] = p.threads;
  j["host"] = p.host;
  j["start_time"] = p.start_time;
  j["end_time"] = p.end_time;
  j["wall_seconds"] = p.wall_seconds;
  j["particles"] = p.particles;
  j["fluid"] = p.fluid;
  j["wall"] = p.wall;
  j["dummy"] = p.dummy;
  j["steps"] = p.steps;
  j["simulated_time"] = p.simulated_time;
  j["particle_steps_per_second"] = p.particle_steps_per_second;
  j["mean_ppe_iterations"] = p.mean_ppe_iterations;
  if (const GreenWaterConfig* g = p.green_water) {
    const GreenWaterProtection& q = g->protection;
    nlohmann::ordered_json protection = {{"type", q.type}};
    if (q.type != "none") {
      protection["orientation"] = q.orientation;
      protection["length"] = q.length;
      protection["thickness"] = q.thickness;
      if (q.orientation == "horizontal") protection["level"] = q.level;
      if (q.type == "grating") {
        protection["slat_angle"] = q.slat_angle;
        protection["slat_pitch"] = q.slat_pitch;
        protection["slat_thickness"] = q.slat_thickness;
      }
    }
    j["green_water"] = {{"h0", g->h0},
                        {"h1", g->h1},
                        {"resolution", g->resolution},
                        {"tank_length", g->tank_length},
                        {"tank_height", g->tank_height},
                        {"reservoir_length", g->reservoir_length},
                        {"structure_x", g->structure_x},
                        {"deck_height", g->deck_height},
                        {"b0", g->b0},
                        {"a0_height", g->a0_height},
                        {"a0_thickness", g->a0_thickness},
                        {"wp0_x", g->wp0_x},
                        {"c0_height", g->c0_height},
                        {"protection", protection}};
    // The deck and protection as the lattice built them (null where a body has no particle).
    nlohmann::ordered_json built = {{"deck_height", p.as_built.deck_height}};
    if (q.type != "none") {
      built["protection_length"] = p.as_built.protection_length;
      built["protection_thickness"] = p.as_built.protection_thickness;
    }
    j["green_water"]["as_built"] = built;
  }
  std::vector<RunSegment> segments = p.earlier_segments;
  segments.push_back({kGitCommit, p.threads, p.start_time, p.end_time, p.wall_seconds, p.step_from,
                      std::max(p.steps, p.step_from), p.status});
  double total = 0.0;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const RunSegment& s : segments) {
    total += s.wall_seconds;
    list.push_back({{"git_commit", s.git_commit},
                    {"threads", s.threads},
                    {"start_time", s.start_time},
                    {"end_time", s.end_time},
                    {"wall_seconds", s.wall_seconds},
                    {"step_from", s.step_from},
                    {"step_to", s.step_to},
                    {"status", s.status}});
  }
  j["wall_seconds_total"] = total;
  j["segments"] = list;
  // Invalid UTF-8 (a host name, a command line) is replaced rather than aborting the run.
  const std::string text = j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
  writeAtomically(path, [&](std::ostream& out) { out << text << '\n'; });
}

void writeTextFile(const std::filesystem::path& path, const std::string& text) {
  writeAtomically(path, [&](std::ostream& out) { out << text; });
}

std::vector<RunSegment> readSegments(const std::filesystem::path& path, std::string& problem) {
  problem.clear();
  std::ifstream in(path);
  if (!in) {
    problem = "no " + path.string();
    return {};
  }
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) {
    problem = path.string() + " is not a JSON object";
    return {};
  }
  auto text = [](const nlohmann::json& o, const char* key) {
    return o.contains(key) && o[key].is_string() ? o[key].get<std::string>() : std::string();
  };
  auto number = [](const nlohmann::json& o, const char* key, double fallback) {
    return o.contains(key) && o[key].is_number() ? o[key].get<double>() : fallback;
  };
  // A count read from the file: the fallback when it is not a whole number a long holds (a
  // hand-edited 1e300 would make the conversion undefined).
  auto count = [&](const nlohmann::json& o, const char* key, double fallback) {
    const double v = number(o, key, fallback);
    return std::abs(v) < 9.0e18 && v == std::floor(v) ? static_cast<long>(v)
                                                      : static_cast<long>(fallback);
  };
  auto segment = [&](const nlohmann::json& o) {
    RunSegment s;
    s.git_commit = text(o, "git_commit");
    s.threads = static_cast<int>(std::clamp(count(o, "threads", 1), 1L, 1L << 20));
    s.start_time = text(o, "start_time");
    s.end_time = text(o, "end_time");
    s.wall_seconds = number(o, "wall_seconds", 0.0);
    s.step_from = count(o, "step_from", -1.0);  // -1: not recorded
    s.step_to = count(o, "step_to", static_cast<double>(count(o, "steps", 0.0)));
    s.status = text(o, "status");
    if (s.status == "running") s.status = "killed";
    return s;
  };
  std::vector<RunSegment> out;
  if (j.contains("segments") && j["segments"].is_array()) {
    for (const auto& o : j["segments"])
      if (o.is_object()) out.push_back(segment(o));
  } else {
    out.push_back(segment(j));
  }
  return out;
}

std::string utcNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string runStatus(const std::filesystem::path& dir, std::string* reason) {
  std::ifstream in(dir / "provenance.json");
  if (!in) return "";
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (reason && j.contains("reason")) *reason = j.value("reason", "");
    return j.value("status", "");
  } catch (const std::exception&) {
    return "";
  }
}

}  // namespace greenmps
