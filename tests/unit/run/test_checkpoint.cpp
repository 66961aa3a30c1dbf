// Checkpoint files (run/checkpoint.hpp): exact round trip, other versions, the coarse operator,
// fallback to the previous one when the newest is damaged, refusal of another case.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>

#include "../test_helpers.hpp"
#include "case/case_loader.hpp"
#include "case/geometry.hpp"
#include "run/checkpoint.hpp"
#include "run/run.hpp"

namespace greenmps {
namespace {

namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  fs::path dir =
      fs::temp_directory_path() / ("greenmps_ckpt_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

RunState sampleState() {
  RunState s;
  s.time = 0.1234567890123;
  s.solver_time = 0.1234567890121;
  s.steps = 1234;
  s.next_sample = 124;
  s.next_snapshot = 7;
  s.next_checkpoint = 2;
  s.snapshot_index = 7;
  s.samples = 124;
  s.removed_total = 3;
  s.ppe_failures = 2;
  s.iteration_sum = 45678.0;
  s.last_speed = 1.25;
  s.domain_lo = {-0.5, -0.25};
  s.domain_hi = {1.5, 0.75};
  s.initial_total = 100;
  s.initial_fluid = 60;
  return s;
}

// What readCheckpoint<2>(dir) throws; "" when it reads the checkpoint.
std::string readError(const fs::path& dir) {
  try {
    readCheckpoint<2>(dir);
  } catch (const CheckpointError& e) {
    return e.what();
  }
  return "";
}

// A 2 × 2 coarse operator [[4, −1], [−1, 3]] on a 2 × 1 grid of cells.
CoarseOperatorState sampleCoarse() {
  CoarseOperatorState s;
  s.age = 3;
  s.lo = {-2, 7};
  s.dims = {2, 1};
  s.table = {1, 0};
  s.outer = {0, 2, 4};
  s.inner = {0, 1, 0, 1};
  s.values = {4.0, -1.0, -1.0, 3.0 + 1.0 / 3.0};
  return s;
}

template <class T>
bool sameBytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         std::memcmp(static_cast<const void*>(a.data()), static_cast<const void*>(b.data()),
                     a.size() * sizeof(T)) == 0;
}

TEST(Checkpoint, RoundTripIsExact) {
  const fs::path dir = freshDir("roundtrip");
  const CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.01);
  Particles<2> p = buildParticles<2>(c);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity[i] = Vec<2>(1.0 / 3.0 + static_cast<double>(i), -1e-300);
    p.pressure[i] = std::sqrt(static_cast<double>(i));
    p.pnd[i] = 6.5 + 1e-16 * static_cast<double>(i);
    p.surface[i] = static_cast<std::uint8_t>(i % 2);
  }
  std::vector<Vec<2>> origin = p.position;
  for (auto& x : origin) x += Vec<2>(1e-3 / 3.0, -2e-17);
  const CoarseOperatorState coarse = sampleCoarse();
  writeCheckpoint(dir, c, sampleState(), p, origin, coarse);
  const Checkpoint<2> k = readCheckpoint<2>(dir);
  EXPECT_EQ(k.file, dir / "state.bin");
  EXPECT_EQ(k.case_name, "test");
  EXPECT_EQ(k.state.time, 0.1234567890123);
  EXPECT_EQ(k.state.solver_time, 0.1234567890121);
  EXPECT_EQ(k.state.steps, 1234);
  EXPECT_EQ(k.state.samples, 124);
  EXPECT_EQ(k.state.snapshot_index, 7);
  EXPECT_EQ(k.state.ppe_failures, 2);
  EXPECT_EQ(k.state.domain_hi[1], 0.75);
  EXPECT_EQ(k.state.initial_fluid, 60);
  EXPECT_EQ(k.particles.size(), p.size());
  EXPECT_EQ(k.particles.owned, p.owned);
  EXPECT_TRUE(sameBytes(k.particles.position, p.position));
  EXPECT_TRUE(sameBytes(k.particles.velocity, p.velocity));
  EXPECT_TRUE(sameBytes(k.particles.pressure, p.pressure));
  EXPECT_TRUE(sameBytes(k.particles.pnd, p.pnd));
  EXPECT_TRUE(sameBytes(k.particles.kind, p.kind));
  EXPECT_TRUE(sameBytes(k.particles.surface, p.surface));
  EXPECT_TRUE(sameBytes(k.particles.id, p.id));
  EXPECT_TRUE(sameBytes(k.particles.body, p.body));
  EXPECT_TRUE(sameBytes(k.particles.area, p.area));
  EXPECT_TRUE(sameBytes(k.list_origin, origin));
  EXPECT_EQ(k.coarse.age, coarse.age);
  EXPECT_EQ(k.coarse.lo, coarse.lo);
  EXPECT_EQ(k.coarse.dims, coarse.dims);
  EXPECT_EQ(k.coarse.table, coarse.table);
  EXPECT_EQ(k.coarse.outer, coarse.outer);
  EXPECT_EQ(k.coarse.inner, coarse.inner);
  EXPECT_TRUE(sameBytes(k.coarse.values, coarse.values));
  EXPECT_NO_THROW(checkSameCase(k, c));
  // No kept operator (age 0, empty vectors) reads back as none.
  writeCheckpoint(dir, c, sampleState(), p, origin);
  EXPECT_EQ(readCheckpoint<2>(dir).coarse.age, 0);
  EXPECT_TRUE(readCheckpoint<2>(dir).coarse.table.empty());
  fs::remove_all(dir);
}

// A checkpoint of another format version (an older build's) is refused with what to do.
// The checkpoint is generic in the dimension (its header names it): a 3D particle set comes
// back bit for bit, and a reader of the other dimension refuses it, naming it.
TEST(Checkpoint, A3DCheckpointRoundTripsAndA2DReaderRefusesIt) {
  const fs::path dir = freshDir("three-d");
  const CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.01);
  Particles<3> p;
  for (int i = 0; i < 5; ++i)
    p.add(Vec<3>(0.01 * i, 1.0 / 3.0, -0.02 * i), i < 3 ? Kind::fluid : Kind::wall, i < 3 ? -1 : 0,
          Vec<3>(0.5, -1e-300, 1.0 / 7.0));
  std::vector<Vec<3>> origin = p.position;
  writeCheckpoint(dir, c, sampleState(), p, origin);
  const Checkpoint<3> k = readCheckpoint<3>(dir);
  EXPECT_TRUE(sameBytes(k.particles.position, p.position));
  EXPECT_TRUE(sameBytes(k.particles.velocity, p.velocity));
  EXPECT_TRUE(sameBytes(k.list_origin, origin));
  EXPECT_NE(readError(dir).find("a 3D checkpoint"), std::string::npos) << readError(dir);
}

TEST(Checkpoint, RefusesAnotherVersionSayingWhatToDo) {
  const fs::path dir = freshDir("version");
  const CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.01);
  const Particles<2> p = buildParticles<2>(c);
  writeCheckpoint(dir, c, sampleState(), p, p.position);
  {
    // The version is the 32-bit word after the 8-byte magic (outside the payload checksum).
    std::fstream f(dir / "state.bin", std::ios::in | std::ios::out | std::ios::binary);
    const std::uint32_t old = 2;
    f.seekp(8);
    f.write(reinterpret_cast<const char*>(&old), sizeof old);
  }
  const std::string what = readError(dir);
  EXPECT_NE(what.find("checkpoint version 2"), std::string::npos) << what;
  EXPECT_NE(what.find("without --resume"), std::string::npos) << what;
  fs::remove_all(dir);
}

// A version 3 checkpoint (before pressure_previous, its last field) is read: the field
// starts as the pressure, so the resumed run's first guess is Pⁿ, the version 3 build's.
// The file is made from a version 4 one by cutting the field out and re-sealing it.
TEST(Checkpoint, ReadsVersion3WithThePressureAsThePreviousOne) {
  const fs::path dir = freshDir("v3");
  const CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.01);
  Particles<2> p = buildParticles<2>(c);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.pressure[i] = 10.0 + static_cast<double>(i);
    p.pressure_previous[i] = -1.0f;
  }
  writeCheckpoint(dir, c, sampleState(), p, p.position);
  std::string bytes;
  {
    std::ifstream in(dir / "state.bin", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::string name = "pressure_previous";
  const std::size_t at = bytes.find(name);
  ASSERT_NE(at, std::string::npos);
  const std::size_t begin = at - sizeof(std::uint64_t);  // the name's length
  const std::size_t end = at + name.size() + 2 * sizeof(std::uint64_t) + p.size() * sizeof(float);
  ASSERT_EQ(bytes.compare(end + sizeof(std::uint64_t), 11, "list_origin"), 0);
  bytes.erase(begin, end - begin);
  // Header: magic (8), version (4), dimension (4), payload size (8); checksum after it.
  constexpr std::size_t kPayload = 24;
  const std::uint32_t version = 3;
  std::memcpy(bytes.data() + 8, &version, sizeof version);
  const std::uint64_t size = bytes.size() - kPayload - sizeof(std::uint64_t);
  std::memcpy(bytes.data() + 16, &size, sizeof size);
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64 of the payload
  for (std::size_t k = kPayload; k < kPayload + size; ++k) {
    h ^= static_cast<unsigned char>(bytes[k]);
    h *= 1099511628211ull;
  }
  std::memcpy(bytes.data() + kPayload + size, &h, sizeof h);
  {
    std::ofstream out(dir / "state.bin", std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  const Checkpoint<2> k = readCheckpoint<2>(dir);
  ASSERT_EQ(k.particles.size(), p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(k.particles.pressure[i], p.pressure[i]);
    EXPECT_EQ(k.particles.pressure_previous[i], static_cast<float>(p.pressure[i]));
  }
  fs::remove_all(dir);
}

// A coarse section that would index outside A_c (a file from a faulty writer: the checksum
// is right) is refused before any factorisation reads it, and so is a table naming an
// aggregate A_c does not have.
TEST(Checkpoint, RefusesACoarseOperatorIndexingOutsideItself) {
  const fs::path dir = freshDir("coarse");
  const CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.01);
  const Particles<2> p = buildParticles<2>(c);
  // Why a checkpoint holding `coarse` (alone in the folder: no previous.bin) is refused.
  auto refusal = [&](const CoarseOperatorState& coarse) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    writeCheckpoint(dir, c, sampleState(), p, p.position, coarse);
    return readError(dir);
  };
  CoarseOperatorState bad = sampleCoarse();
  bad.inner[1] = 2;  // a 2 × 2 matrix has rows 0 and 1
  EXPECT_NE(refusal(bad).find("coarse operator"), std::string::npos);
  bad = sampleCoarse();
  bad.table[0] = 5;
  EXPECT_NE(refusal(bad).find("coarse operator"), std::string::npos);
  // A table that does not match its grid (a step would read past it).
  bad = sampleCoarse();
  bad.dims = {1000000, 1000000};
  EXPECT_NE(refusal(bad).find("coarse operator"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Checkpoint, DamagedNewestFallsBackToPrevious) {
  const fs::path dir = freshDir("fallback");
  const CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.02);
  const Particles<2> p = buildParticles<2>(c);
  RunState first = sampleState();
  first.steps = 1;
  writeCheckpoint(dir, c, first, p, p.position);
  RunState second = sampleState();
  second.steps = 2;
  writeCheckpoint(dir, c, second, p, p.position);
  EXPECT_EQ(readCheckpoint<2>(dir).state.steps, 2);
  // A stray temporary (a kill during a write) is ignored.
  std::ofstream(dir / "state.bin.tmp") << "half a checkpoint";
  EXPECT_EQ(readCheckpoint<2>(dir).state.steps, 2);
  // One flipped byte in the newest: the checksum catches it and the previous one is used.
  {
    std::fstream f(dir / "state.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x5a');
  }
  const Checkpoint<2> k = readCheckpoint<2>(dir);
  EXPECT_EQ(k.state.steps, 1);
  EXPECT_EQ(k.file, dir / "previous.bin");
  // Both damaged (truncated): a clear error, not a crash.
  fs::resize_file(dir / "previous.bin", 100);
  try {
    readCheckpoint<2>(dir);
    FAIL() << "expected CheckpointError";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("no usable checkpoint"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
  EXPECT_THROW(readCheckpoint<2>(dir), CheckpointError);
}

TEST(Checkpoint, RefusesAnotherCaseNamingTheLine) {
  const fs::path dir = freshDir("othercase");
  CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.02);
  const Particles<2> built = buildParticles<2>(c);
  writeCheckpoint(dir, c, sampleState(), built, built.position);
  const Checkpoint<2> k = readCheckpoint<2>(dir);
  // The checkpoint intervals change when checkpoints are written, not the results.
  c.time.checkpoint_interval = 0.5;
  c.time.checkpoint_wall_interval = 1.0;
  EXPECT_NO_THROW(checkSameCase(k, c));
  // Nor does the description (a study member's, since members have their own).
  c.description = "study s, member m: green_water.h0=0.3";
  EXPECT_NO_THROW(checkSameCase(k, c));
  c.time.end = 2.0;
  try {
    checkSameCase(k, c);
    FAIL() << "expected CheckpointError";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("\"end = 2.0\""), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Checkpoint, ResumesTheCaseOfAnEarlierVersionWithoutTheKeysAddedSince) {
  // An earlier version wrote no particles.jitter / jitter_seed / packing (added with their
  // defaults, which keep its behaviour): the same case, so the resume goes on. A value that differs
  // from the default is still refused, naming the line.
  const fs::path dir = freshDir("olderversion");
  CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.02);
  const Particles<2> built = buildParticles<2>(c);
  writeCheckpoint(dir, c, sampleState(), built, built.position);
  Checkpoint<2> k = readCheckpoint<2>(dir);
  for (const std::string line : {"jitter = 0.0\n", "jitter_seed = 1\n", "packing = \"square\"\n"}) {
    const auto at = k.case_text.find(line);
    ASSERT_NE(at, std::string::npos) << k.case_text;
    k.case_text.erase(at, line.size());
  }
  EXPECT_NO_THROW(checkSameCase(k, c));
  c.particles.jitter = 0.05;
  try {
    checkSameCase(k, c);
    FAIL() << "expected CheckpointError";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("\"jitter = 0.05\""), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
// An earlier version's elevation probe has no `measure`: it read the highest particle, while
// today's default is the water column. Read back as what it ran, the checkpoint is refused
// for a case that now measures "column", naming the line, and resumes one set to "highest".
TEST(Checkpoint, AnEarlierGaugeWithoutMeasureReadsBackAsTheHighestParticle) {
  const fs::path dir = freshDir("oldgauge");
  CaseConfig c = test::tankCase(0.2, 0.1, 0.15, 0.02);
  ProbeConfig gauge;
  gauge.name = "eta";
  gauge.type = "elevation";
  gauge.x = 0.05;
  c.probes.push_back(gauge);
  const Particles<2> built = buildParticles<2>(c);
  writeCheckpoint(dir, c, sampleState(), built, built.position);
  Checkpoint<2> k = readCheckpoint<2>(dir);
  const std::string line = "measure = \"column\"\n";
  const auto at = k.case_text.find(line);
  ASSERT_NE(at, std::string::npos) << k.case_text;
  k.case_text.erase(at, line.size());
  try {
    checkSameCase(k, c);
    FAIL() << "expected CheckpointError";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("the checkpoint's is \"measure = \"highest\"\""),
              std::string::npos)
        << e.what();
  }
  c.probes.back().measure = "highest";
  EXPECT_NO_THROW(checkSameCase(k, c));
  fs::remove_all(dir);
}

}  // namespace greenmps
