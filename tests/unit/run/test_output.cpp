// Run-folder writers (run/vtu.hpp, run/series.hpp, run/provenance.hpp): CSV text, flush-on-write,
// .pvd index, provenance.json, and VTU files read back by a small independent parser of the
// appended-binary layout.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run/provenance.hpp"
#include "run/series.hpp"
#include "run/vtu.hpp"

namespace greenmps {
namespace {

namespace fs = std::filesystem;

/// A fresh, empty folder per test, removed afterwards.
class OutputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("greenmps_output_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST_F(OutputTest, SeriesHeaderAndRowsAreExact) {
  const fs::path p = dir_ / "probe.csv";
  {
    SeriesWriter w(p, {"Fx [N/m]", "Fy [N/m]"});
    w.write(0.0, {1.5, -2.0});
    w.write(0.001, {1.0 / 3.0, 1e-20});
    w.write(2.5, {123456789012.0, 0.1});
  }
  EXPECT_EQ(readText(p),
            "time [s],Fx [N/m],Fy [N/m]\n"
            "0,1.5,-2\n"
            "0.001,0.3333333333,1e-20\n"
            "2.5,1.23456789e+11,0.1\n");
}

TEST_F(OutputTest, SeriesRowsAreOnDiskBeforeClose) {
  const fs::path p = dir_ / "wave.csv";
  SeriesWriter w(p, {"eta [m]"});
  EXPECT_EQ(readText(p), "time [s],eta [m]\n");
  w.write(0.25, {0.125});
  EXPECT_EQ(readText(p), "time [s],eta [m]\n0.25,0.125\n");
  SeriesWriter moved(std::move(w));
  moved.write(0.5, {0.0625});
  EXPECT_EQ(readText(p), "time [s],eta [m]\n0.25,0.125\n0.5,0.0625\n");
}

// The read-back the run's silent-probe warning uses: every row counted (a resumed run's
// earlier ones too), zero only while every value after the time column is 0 (−0 included,
// as a force probe writes −Σ 0 · area).
TEST_F(OutputTest, SeriesReadBackCountsRowsAndSeesAnyNonZeroValue) {
  const fs::path p = dir_ / "force.csv";
  {
    SeriesWriter w(p, {"Fx [N/m]", "Fy [N/m]"});
    w.write(0.0, {0.0, -0.0});
    w.write(0.5, {0.0, 0.0});
  }
  SeriesReadback r = readBackSeries(p);
  EXPECT_EQ(r.rows, 2u);
  EXPECT_DOUBLE_EQ(r.last_time, 0.5);
  EXPECT_TRUE(r.all_zero);
  {
    std::ofstream out(p, std::ios::app);
    out << "1,0,1e-300\n";  // one value off zero, in the last column of the last row
  }
  r = readBackSeries(p);
  EXPECT_EQ(r.rows, 3u);
  EXPECT_DOUBLE_EQ(r.last_time, 1.0);
  EXPECT_FALSE(r.all_zero);
  EXPECT_THROW(readBackSeries(dir_ / "missing.csv"), std::runtime_error);
}

TEST_F(OutputTest, SeriesRejectsBadPathAndWrongWidth) {
  const fs::path bad = dir_ / "missing_dir" / "x.csv";
  try {
    SeriesWriter w(bad, {"p [Pa]"});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::strerror(ENOENT)), std::string::npos) << e.what();
  }
  SeriesWriter w(dir_ / "p.csv", {"p [Pa]"});
  EXPECT_THROW(w.write(0.0, {1.0, 2.0}), std::invalid_argument);
}

TEST_F(OutputTest, PvdListsSnapshotsAndTruncates) {
  const fs::path p = dir_ / "particles.pvd";
  PvdIndex pvd(p);
  pvd.add(0.0, "particles_000000.vtu");
  pvd.add(0.1, "particles_000001.vtu");
  pvd.add(0.2, "particles_000002.vtu");
  const std::string expected_head =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n"
      "  <Collection>\n"
      "    <DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"particles_000000.vtu\"/>\n"
      "    <DataSet timestep=\"0.1\" group=\"\" part=\"0\" file=\"particles_000001.vtu\"/>\n";
  const std::string tail = "  </Collection>\n</VTKFile>\n";
  EXPECT_EQ(
      readText(p),
      expected_head +
          "    <DataSet timestep=\"0.2\" group=\"\" part=\"0\" file=\"particles_000002.vtu\"/>\n" +
          tail);
  EXPECT_FALSE(fs::exists(dir_ / "particles.pvd.tmp"));

  pvd.truncateAfter(0.1);
  EXPECT_EQ(readText(p), expected_head + tail);

  // A resumed run starts with a fresh index: truncateAfter picks up the file on disk.
  pvd.add(0.2, "particles_000002.vtu");
  PvdIndex resumed(p);
  resumed.truncateAfter(0.1);
  EXPECT_EQ(readText(p), expected_head + tail);
  resumed.add(0.15, "particles_000002.vtu");
  EXPECT_NE(
      readText(p).find("timestep=\"0.15\" group=\"\" part=\"0\" file=\"particles_000002.vtu\""),
      std::string::npos);
}

TEST_F(OutputTest, ProvenanceParsesBackWithAllFields) {
  Provenance prov;
  prov.status = "completed";
  prov.case_file = "cases/green_water.toml";
  prov.case_name = "green_water";
  prov.command_line = "greenmps run \"cases/green_water.toml\"";
  prov.threads = 8;
  prov.host = "node-1";
  prov.start_time = utcNow();
  prov.end_time = prov.start_time;
  prov.wall_seconds = 12.5;
  prov.particles = 1000;
  prov.fluid = 700;
  prov.wall = 100;
  prov.dummy = 200;
  prov.steps = 42;
  prov.simulated_time = 0.5;
  prov.particle_steps_per_second = 3.36e3;
  prov.mean_ppe_iterations = 17.25;
  const fs::path p = dir_ / "provenance.json";
  writeProvenance(p, prov);
  EXPECT_FALSE(fs::exists(dir_ / "provenance.json.tmp"));

  const std::string text = readText(p);
  EXPECT_NE(text.find("\n  \"version\": "), std::string::npos) << "2-space indent expected";
  const auto j = nlohmann::json::parse(text);
  for (const char* key : {"version",
                          "git_commit",
                          "compiler",
                          "build_type",
                          "status",
                          "reason",
                          "case_file",
                          "case_name",
                          "command_line",
                          "threads",
                          "host",
                          "start_time",
                          "end_time",
                          "wall_seconds",
                          "particles",
                          "fluid",
                          "wall",
                          "dummy",
                          "steps",
                          "simulated_time",
                          "particle_steps_per_second",
                          "mean_ppe_iterations"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["status"], "completed");
  EXPECT_EQ(j["command_line"], prov.command_line);
  EXPECT_EQ(j["threads"], 8);
  EXPECT_EQ(j["particles"], 1000u);
  EXPECT_EQ(j["steps"], 42);
  EXPECT_DOUBLE_EQ(j["mean_ppe_iterations"].get<double>(), 17.25);
  EXPECT_FALSE(j["version"].get<std::string>().empty());
  ASSERT_EQ(j["segments"].size(), 1u);  // a run never resumed: one segment, its own
  EXPECT_EQ(j["segments"][0]["step_to"], 42);
  EXPECT_DOUBLE_EQ(j["wall_seconds_total"].get<double>(), 12.5);
}

// A green-water run records its site and, beside it, the deck and protection as built
// (greenWaterAsBuilt); a length the lattice could not give is null, not a number.
TEST_F(OutputTest, ProvenanceRecordsTheGreenWaterSiteAsBuilt) {
  GreenWaterConfig g;
  g.protection.type = "solid";
  g.protection.orientation = "horizontal";
  g.protection.length = 0.04;
  g.protection.thickness = 0.006;
  Provenance prov;
  prov.green_water = &g;
  prov.as_built = {0.12375, 0.0375, std::numeric_limits<double>::quiet_NaN()};
  const fs::path p = dir_ / "provenance.json";
  writeProvenance(p, prov);
  const auto j = nlohmann::json::parse(readText(p));
  ASSERT_TRUE(j["green_water"].contains("as_built"));
  const auto& built = j["green_water"]["as_built"];
  EXPECT_DOUBLE_EQ(built["deck_height"].get<double>(), 0.12375);
  EXPECT_DOUBLE_EQ(built["protection_length"].get<double>(), 0.0375);
  EXPECT_TRUE(built["protection_thickness"].is_null());
  EXPECT_DOUBLE_EQ(j["green_water"]["protection"]["length"].get<double>(), 0.04);
}

// A resumed run lists every segment with its build and sums their wall times; readSegments
// reads them back for the next resume, and turns a segment left "running" into "killed".
TEST_F(OutputTest, SegmentsOfAResumedRunReadBackAndSum) {
  Provenance prov;
  prov.status = "running";
  prov.threads = 2;
  prov.start_time = "2026-12-14T05:00:00Z";
  prov.step_from = 300;
  prov.steps = 300;
  prov.earlier_segments = {
      {"aaaa", 1, "2026-12-14T04:00:00Z", "2026-12-14T04:10:00Z", 600.0, 0, 200, "interrupted"},
      {"bbbb", 2, "2026-12-14T04:20:00Z", "", 250.0, 200, 300, "running"}};
  const fs::path p = dir_ / "provenance.json";
  writeProvenance(p, prov);
  const auto j = nlohmann::json::parse(readText(p));
  ASSERT_EQ(j["segments"].size(), 3u);
  EXPECT_DOUBLE_EQ(j["wall_seconds_total"].get<double>(), 850.0);
  EXPECT_EQ(j["segments"][2]["step_from"], 300);

  std::string problem;
  const std::vector<RunSegment> back = readSegments(p, problem);
  EXPECT_TRUE(problem.empty()) << problem;
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[0].git_commit, "aaaa");
  EXPECT_EQ(back[0].status, "interrupted");
  EXPECT_EQ(back[1].status, "killed");  // "running" in the file, its process gone
  EXPECT_EQ(back[1].step_from, 200);
  EXPECT_EQ(back[1].step_to, 300);
  EXPECT_DOUBLE_EQ(back[1].wall_seconds, 250.0);
  EXPECT_EQ(back[2].status, "killed");
}

TEST_F(OutputTest, SegmentsOfAnOlderProvenanceAreItsTopLevelFields) {
  const fs::path p = dir_ / "provenance.json";
  {
    std::ofstream out(p);
    out << R"({"git_commit": "ce14942f7d26", "status": "interrupted", "threads": 2,
               "start_time": "2026-12-14T03:00:00Z", "end_time": "2026-12-14T03:30:00Z",
               "wall_seconds": 1800.5, "steps": 19040})";
  }
  std::string problem;
  const std::vector<RunSegment> back = readSegments(p, problem);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].git_commit, "ce14942f7d26");
  EXPECT_EQ(back[0].step_from, -1);  // not known
  EXPECT_EQ(back[0].step_to, 19040);
  EXPECT_DOUBLE_EQ(back[0].wall_seconds, 1800.5);

  EXPECT_TRUE(readSegments(dir_ / "missing.json", problem).empty());
  EXPECT_NE(problem.find("missing.json"), std::string::npos);
  {
    std::ofstream out(p);
    out << "{ not json";
  }
  EXPECT_TRUE(readSegments(p, problem).empty());
  EXPECT_NE(problem.find("not a JSON object"), std::string::npos);
}

// Counts that no integer holds (a hand-edited file) read as "not recorded", not as the result
// of an undefined conversion; a thread count is kept within [1, 2^20].
TEST_F(OutputTest, SegmentCountsOutOfRangeReadAsNotRecorded) {
  const fs::path p = dir_ / "provenance.json";
  {
    std::ofstream out(p);
    out << R"({"status": "interrupted", "threads": 1e300, "wall_seconds": 1.0,
               "segments": [{"threads": -5, "step_from": 1e300, "step_to": 2.5,
                             "status": "completed"}]})";
  }
  std::string problem;
  const std::vector<RunSegment> back = readSegments(p, problem);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].threads, 1);
  EXPECT_EQ(back[0].step_from, -1);
  EXPECT_EQ(back[0].step_to, 0);  // 2.5 is no count: the fallback, the absent "steps" (0)
}

TEST(UtcNow, HasIsoFormat) {
  const std::string t = utcNow();
  ASSERT_EQ(t.size(), 20u) << t;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const char want = i == 4 || i == 7 ? '-' : i == 10 ? 'T' : i == 13 || i == 16 ? ':' : 'Z';
    if (i == 19 || want != 'Z')
      EXPECT_EQ(t[i], want) << t;
    else
      EXPECT_TRUE(t[i] >= '0' && t[i] <= '9') << t;
  }
}

// --- A minimal reader of the VTU layout, independent of the writer's code. ---

struct VtuArray {
  std::string type;
  int components = 1;
  std::string bytes;
};

struct VtuFile {
  std::size_t points = 0;
  std::size_t cells = 0;
  std::map<std::string, VtuArray> arrays;

  template <class T>
  std::vector<T> get(const std::string& name, const std::string& type) const {
    const VtuArray& a = arrays.at(name);
    EXPECT_EQ(a.type, type) << name;
    EXPECT_EQ(a.bytes.size() % sizeof(T), 0u) << name;
    std::vector<T> v(a.bytes.size() / sizeof(T));
    if (!v.empty()) std::memcpy(v.data(), a.bytes.data(), a.bytes.size());
    return v;
  }
};

std::string attribute(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const std::size_t at = tag.find(key);
  if (at == std::string::npos) return {};
  const std::size_t begin = at + key.size();
  return tag.substr(begin, tag.find('"', begin) - begin);
}

/// The start tags `<name ...>` of the header, in order.
std::vector<std::string> tags(const std::string& header, const std::string& name) {
  std::vector<std::string> r;
  for (std::size_t at = header.find("<" + name + " "); at != std::string::npos;
       at = header.find("<" + name + " ", at + 1))
    r.push_back(header.substr(at, header.find('>', at) + 1 - at));
  return r;
}

VtuFile readVtu(const fs::path& p) {
  const std::string file = readText(p);
  const std::string marker = "<AppendedData encoding=\"raw\">";
  const std::size_t appended = file.find(marker);
  if (appended == std::string::npos) throw std::runtime_error("no AppendedData");
  const std::size_t data = file.find('_', appended + marker.size()) + 1;
  const std::string header = file.substr(0, appended);
  if (header.find("type=\"UnstructuredGrid\"") == std::string::npos ||
      header.find("byte_order=\"LittleEndian\"") == std::string::npos ||
      header.find("header_type=\"UInt64\"") == std::string::npos)
    throw std::runtime_error("unexpected VTKFile attributes");

  VtuFile vtu;
  const std::vector<std::string> piece = tags(header, "Piece");
  if (piece.size() != 1) throw std::runtime_error("expected one Piece");
  vtu.points = std::stoul(attribute(piece[0], "NumberOfPoints"));
  vtu.cells = std::stoul(attribute(piece[0], "NumberOfCells"));

  for (const std::string& t : tags(header, "DataArray")) {
    EXPECT_EQ(attribute(t, "format"), "appended") << t;
    VtuArray a;
    a.type = attribute(t, "type");
    const std::string comps = attribute(t, "NumberOfComponents");
    a.components = comps.empty() ? 1 : std::stoi(comps);
    const std::size_t at = data + std::stoul(attribute(t, "offset"));
    std::uint64_t size = 0;
    if (at + sizeof size > file.size()) throw std::runtime_error("offset past end");
    std::memcpy(&size, file.data() + at, sizeof size);
    if (at + sizeof size + size > file.size()) throw std::runtime_error("array past end");
    a.bytes = file.substr(at + sizeof size, size);
    vtu.arrays[attribute(t, "Name")] = a;
  }
  return vtu;
}

template <int Dim>
Particles<Dim> sampleParticles(std::size_t n) {
  Particles<Dim> ps;
  for (std::size_t i = 0; i < n; ++i) {
    Vec<Dim> x, u;
    for (int d = 0; d < Dim; ++d) {
      x[d] = 0.01 * static_cast<double>(i) + 0.1 * d + 1.0 / 3.0;
      u[d] = -0.5 * static_cast<double>(i) + d;
    }
    const Kind k = i % 3 == 0 ? Kind::fluid : (i % 3 == 1 ? Kind::wall : Kind::dummy);
    ps.add(x, k, k == Kind::fluid ? -1 : static_cast<std::int32_t>(i % 2), u);
    ps.pressure.back() = 1000.0 * 9.81 * static_cast<double>(i) + 0.125;
    ps.pnd.back() = 6.5 + 1e-3 * static_cast<double>(i);
    ps.surface.back() = static_cast<std::uint8_t>(i % 2);
  }
  return ps;
}

template <int Dim>
void checkRoundTrip(const fs::path& dir, std::size_t n) {
  const Particles<Dim> ps = sampleParticles<Dim>(n);
  const fs::path p = dir / ("particles_" + std::to_string(Dim) + "d.vtu");
  writeVtu<Dim>(p, ps, 0.375);
  EXPECT_FALSE(fs::exists(fs::path(p.string() + ".tmp")));
  const VtuFile vtu = readVtu(p);
  ASSERT_EQ(vtu.points, n);
  ASSERT_EQ(vtu.cells, n);

  const auto time = vtu.get<double>("TimeValue", "Float64");
  ASSERT_EQ(time.size(), 1u);
  EXPECT_EQ(time[0], 0.375);

  const auto points = vtu.get<double>("Points", "Float64");
  EXPECT_EQ(vtu.arrays.at("Points").components, 3);
  const auto velocity = vtu.get<double>("velocity", "Float64");
  const auto pressure = vtu.get<double>("pressure", "Float64");
  const auto pnd = vtu.get<double>("pnd", "Float64");
  const auto kind = vtu.get<std::uint8_t>("kind", "UInt8");
  const auto surface = vtu.get<std::uint8_t>("surface", "UInt8");
  const auto body = vtu.get<std::int32_t>("body", "Int32");
  const auto id = vtu.get<std::int32_t>("id", "Int32");
  const auto connectivity = vtu.get<std::int64_t>("connectivity", "Int64");
  const auto offsets = vtu.get<std::int64_t>("offsets", "Int64");
  const auto types = vtu.get<std::uint8_t>("types", "UInt8");
  ASSERT_EQ(points.size(), 3 * n);
  ASSERT_EQ(velocity.size(), 3 * n);
  ASSERT_EQ(pressure.size(), n);
  ASSERT_EQ(pnd.size(), n);
  ASSERT_EQ(kind.size(), n);
  ASSERT_EQ(surface.size(), n);
  ASSERT_EQ(body.size(), n);
  ASSERT_EQ(id.size(), n);
  ASSERT_EQ(connectivity.size(), n);
  ASSERT_EQ(offsets.size(), n);
  ASSERT_EQ(types.size(), n);

  for (std::size_t i : {std::size_t{0}, std::size_t{1}, n / 2, n - 1}) {
    if (i >= n) continue;
    for (int d = 0; d < 3; ++d) {
      EXPECT_EQ(points[3 * i + d], d < Dim ? ps.position[i][d] : 0.0) << i << "," << d;
      EXPECT_EQ(velocity[3 * i + d], d < Dim ? ps.velocity[i][d] : 0.0) << i << "," << d;
    }
    EXPECT_EQ(pressure[i], ps.pressure[i]) << i;
    EXPECT_EQ(pnd[i], ps.pnd[i]) << i;
    EXPECT_EQ(kind[i], static_cast<std::uint8_t>(ps.kind[i])) << i;
    EXPECT_EQ(surface[i], ps.surface[i]) << i;
    EXPECT_EQ(body[i], ps.body[i]) << i;
    EXPECT_EQ(id[i], ps.id[i]) << i;
    EXPECT_EQ(connectivity[i], static_cast<std::int64_t>(i));
    EXPECT_EQ(offsets[i], static_cast<std::int64_t>(i + 1));
    EXPECT_EQ(types[i], 1u);  // VTK_VERTEX
  }
}

TEST_F(OutputTest, VtuRoundTrip2D) {
  checkRoundTrip<2>(dir_, 37);
}
TEST_F(OutputTest, VtuRoundTrip3D) {
  checkRoundTrip<3>(dir_, 23);
}
TEST_F(OutputTest, VtuWithNoParticles) {
  checkRoundTrip<2>(dir_, 0);
}

TEST_F(OutputTest, VtuRejectsInconsistentFields) {
  Particles<2> ps = sampleParticles<2>(4);
  ps.pressure.pop_back();
  EXPECT_THROW(writeVtu<2>(dir_ / "bad.vtu", ps, 0.0), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir_ / "bad.vtu"));
}

}  // namespace
}  // namespace greenmps
