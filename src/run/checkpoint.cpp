// Checkpoint file: "GMPSCKPT", version, payload size, payload, FNV-1a 64 checksum of the
// payload. The payload holds the case (name, text), the RunState and every particle field as
// listed by Particles::forEachField (name, element size, count, raw little-endian bytes).
#include "run/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <type_traits>
#include <vector>

#include "case/case_loader.hpp"
#include "case/case_writer.hpp"

namespace greenmps {

namespace {

namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little, "checkpoints assume little-endian");

constexpr char kMagic[8] = {'G', 'M', 'P', 'S', 'C', 'K', 'P', 'T'};
// 2: the neighbour lists' build positions; 3: the kept coarse operator; 4: the pressure of
// the step before (CG's extrapolated guess). Version 3 is still read: its runs resume with
// that pressure taken as the current one, so their first step's guess is the plain one.
constexpr std::uint32_t kVersion = 4;
constexpr std::uint32_t kOldestReadable = 3;
constexpr std::size_t kHeaderBytes =
    sizeof kMagic + 2 * sizeof(std::uint32_t) + sizeof(std::uint64_t);

std::uint64_t fnv1a(const char* data, std::size_t n) {
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void putString(const std::string& s) {
    put<std::uint64_t>(s.size());
    bytes_ += s;
  }
  void putRaw(const void* data, std::size_t n) {
    if (n > 0) bytes_.append(static_cast<const char*>(data), n);
  }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, std::size_t begin, std::size_t end, const fs::path& file)
      : bytes_(bytes), at_(begin), end_(end), file_(file) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v;
    std::memcpy(&v, take(sizeof v), sizeof v);
    return v;
  }
  std::string getString() {
    const auto n = get<std::uint64_t>();
    const char* p = take(n);
    return std::string(p, n);
  }
  const char* take(std::uint64_t n) {
    if (n > end_ - at_) throw CheckpointError(file_.string() + ": truncated payload");
    const char* p = bytes_.data() + at_;
    at_ += n;
    return p;
  }
  bool done() const { return at_ == end_; }

 private:
  const std::string& bytes_;
  std::size_t at_, end_;
  fs::path file_;
};

void putState(Writer& w, const RunState& s) {
  w.put(s.time);
  w.put(s.solver_time);
  for (std::int64_t v :
       {s.steps, s.next_sample, s.next_snapshot, s.next_checkpoint, s.snapshot_index, s.samples,
        s.removed_total, s.courant_warnings, s.ppe_failures, s.initial_total, s.initial_fluid,
        s.initial_wall, s.initial_dummy})
    w.put(v);
  for (double v : {s.iteration_sum, s.last_speed, s.domain_lo[0], s.domain_lo[1], s.domain_hi[0],
                   s.domain_hi[1]})
    w.put(v);
}

RunState getState(Reader& r) {
  RunState s;
  s.time = r.get<double>();
  s.solver_time = r.get<double>();
  for (std::int64_t* v :
       {&s.steps, &s.next_sample, &s.next_snapshot, &s.next_checkpoint, &s.snapshot_index,
        &s.samples, &s.removed_total, &s.courant_warnings, &s.ppe_failures, &s.initial_total,
        &s.initial_fluid, &s.initial_wall, &s.initial_dummy})
    *v = r.get<std::int64_t>();
  for (double* v : {&s.iteration_sum, &s.last_speed, &s.domain_lo[0], &s.domain_lo[1],
                    &s.domain_hi[0], &s.domain_hi[1]})
    *v = r.get<double>();
  return s;
}

template <class T>
void putVector(Writer& w, const std::vector<T>& v) {
  w.put<std::uint64_t>(v.size());
  w.putRaw(static_cast<const void*>(v.data()), v.size() * sizeof(T));
}

template <class T>
std::vector<T> getVector(Reader& r) {
  const auto n = r.get<std::uint64_t>();
  std::vector<T> v;
  // The size is checked against the bytes left before anything is allocated.
  if (n > std::numeric_limits<std::uint64_t>::max() / sizeof(T)) r.take(n);  // throws
  const char* bytes = r.take(n * sizeof(T));
  v.resize(n);
  if (n > 0) std::memcpy(static_cast<void*>(v.data()), bytes, n * sizeof(T));
  return v;
}

template <int Dim>
std::string encode(const CaseConfig& config, const RunState& state, const Particles<Dim>& particles,
                   const std::vector<Vec<Dim>>& list_origin, const CoarseOperatorState& coarse) {
  Writer payload;
  const std::string text = checkpointCaseText(config);
  payload.putString(config.name);
  payload.put(fnv1a(text.data(), text.size()));
  payload.putString(text);
  putState(payload, state);
  payload.put<std::uint64_t>(particles.size());
  payload.put<std::uint64_t>(particles.owned);
  payload.put<std::uint64_t>(particles.ghost);
  // forEachField has no const overload; it is only read here.
  auto& p = const_cast<Particles<Dim>&>(particles);
  p.forEachField([&](const char* name, auto& field) {
    using T = typename std::decay_t<decltype(field)>::value_type;
    payload.putString(name);
    payload.put<std::uint64_t>(sizeof(T));
    payload.put<std::uint64_t>(field.size());
    payload.putRaw(static_cast<const void*>(field.data()), field.size() * sizeof(T));
  });
  payload.putString("list_origin");
  payload.put<std::uint64_t>(list_origin.size());
  payload.putRaw(static_cast<const void*>(list_origin.data()),
                 list_origin.size() * sizeof(Vec<Dim>));
  payload.putString("coarse");
  payload.put<std::int64_t>(coarse.age);
  putVector(payload, coarse.lo);
  putVector(payload, coarse.dims);
  putVector(payload, coarse.table);
  putVector(payload, coarse.outer);
  putVector(payload, coarse.inner);
  putVector(payload, coarse.values);
  Writer file;
  file.putRaw(kMagic, sizeof kMagic);
  file.put(kVersion);
  file.put(static_cast<std::uint32_t>(Dim));
  file.put<std::uint64_t>(payload.bytes().size());
  file.putRaw(payload.bytes().data(), payload.bytes().size());
  file.put(fnv1a(payload.bytes().data(), payload.bytes().size()));
  return std::move(file.bytes());
}

template <int Dim>
Checkpoint<Dim> decode(const std::string& bytes, const fs::path& file) {
  const std::string where = file.string() + ": ";
  if (bytes.size() < kHeaderBytes + sizeof(std::uint64_t) ||
      std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw CheckpointError(where + "not a greenmps checkpoint");
  Reader header(bytes, sizeof kMagic, kHeaderBytes, file);
  const auto version = header.get<std::uint32_t>();
  const auto dim = header.get<std::uint32_t>();
  const auto size = header.get<std::uint64_t>();
  if (version < kOldestReadable || version > kVersion)
    throw CheckpointError(where + "checkpoint version " + std::to_string(version) +
                          ", this build reads versions " + std::to_string(kOldestReadable) +
                          " to " + std::to_string(kVersion) +
                          " (written by another greenmps build: finish the run with that "
                          "build, or run it again from the start without --resume)");
  if (dim != static_cast<std::uint32_t>(Dim))
    throw CheckpointError(where + "a " + std::to_string(dim) + "D checkpoint");
  if (size != bytes.size() - kHeaderBytes - sizeof(std::uint64_t))
    throw CheckpointError(where + "truncated or damaged (size mismatch)");
  std::uint64_t checksum;
  std::memcpy(&checksum, bytes.data() + kHeaderBytes + size, sizeof checksum);
  if (checksum != fnv1a(bytes.data() + kHeaderBytes, size))
    throw CheckpointError(where + "damaged (checksum mismatch)");

  Reader r(bytes, kHeaderBytes, kHeaderBytes + size, file);
  Checkpoint<Dim> c;
  c.file = file;
  c.case_name = r.getString();
  const auto case_hash = r.get<std::uint64_t>();
  c.case_text = r.getString();
  if (case_hash != fnv1a(c.case_text.data(), c.case_text.size()))
    throw CheckpointError(where + "damaged (case hash mismatch)");
  c.state = getState(r);
  const auto n = r.get<std::uint64_t>();
  c.particles.owned = r.get<std::uint64_t>();
  c.particles.ghost = r.get<std::uint64_t>();
  c.particles.forEachField([&](const char* name, auto& field) {
    using T = typename std::decay_t<decltype(field)>::value_type;
    if (version < 4 && std::strcmp(name, "pressure_previous") == 0) {
      field.resize(n);  // not in version 3: set from the pressure below, once it is read
      return;
    }
    const std::string stored = r.getString();
    const auto element = r.get<std::uint64_t>();
    const auto count = r.get<std::uint64_t>();
    if (stored != name || element != sizeof(T) || count != n)
      throw CheckpointError(where + "field \"" + stored + "\" does not match \"" + name +
                            "\" of this build");
    field.resize(count);
    std::memcpy(static_cast<void*>(field.data()), r.take(count * sizeof(T)), count * sizeof(T));
  });
  if (version < 4) {
    // No trend yet: the first resumed guess is P itself, as the version 3 build's was.
    for (std::size_t k = 0; k < n; ++k)
      c.particles.pressure_previous[k] = static_cast<float>(c.particles.pressure[k]);
  }
  if (r.getString() != "list_origin" || r.get<std::uint64_t>() != n)
    throw CheckpointError(where + "the neighbour lists' positions do not match the particles");
  c.list_origin.resize(n);
  std::memcpy(static_cast<void*>(c.list_origin.data()), r.take(n * sizeof(Vec<Dim>)),
              n * sizeof(Vec<Dim>));
  if (r.getString() != "coarse") throw CheckpointError(where + "no coarse operator section");
  const auto age = r.get<std::int64_t>();
  if (age < 0 || age > std::numeric_limits<int>::max())
    throw CheckpointError(where + "coarse operator age " + std::to_string(age) + " out of range");
  c.coarse.age = static_cast<int>(age);
  c.coarse.lo = getVector<std::int64_t>(r);
  c.coarse.dims = getVector<std::int64_t>(r);
  c.coarse.table = getVector<std::int32_t>(r);
  c.coarse.outer = getVector<std::int32_t>(r);
  c.coarse.inner = getVector<std::int32_t>(r);
  c.coarse.values = getVector<double>(r);
  const std::string problem = coarseStateProblem(c.coarse, Dim);
  if (!problem.empty())
    throw CheckpointError(where + "damaged coarse operator section (" + problem + ")");
  if (!r.done()) throw CheckpointError(where + "unexpected data after the particle fields");
  if (c.particles.owned + c.particles.ghost != n)
    throw CheckpointError(where + "owned + ghost != particle count");
  return c;
}

std::string readAll(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw CheckpointError(file.string() + ": cannot open: " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void fsyncPath(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) return;  // best effort for folders on file systems that refuse it
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

std::string checkpointCaseText(const CaseConfig& config) {
  CaseConfig c = config;
  c.time.checkpoint_interval = 0.0;
  c.time.checkpoint_wall_interval = 0.0;
  c.source_file.clear();
  return caseIdentityText(c);
}

template <int Dim>
void writeCheckpoint(const fs::path& dir, const CaseConfig& config, const RunState& state,
                     const Particles<Dim>& particles, const std::vector<Vec<Dim>>& list_origin,
                     const CoarseOperatorState& coarse) {
  if (list_origin.size() != particles.size())
    throw CheckpointError(dir.string() + ": " + std::to_string(list_origin.size()) +
                          " list positions for " + std::to_string(particles.size()) + " particles");
  const std::string bytes = encode(config, state, particles, list_origin, coarse);
  const fs::path tmp = dir / "state.bin.tmp";
  const fs::path current = dir / "state.bin";
  const fs::path previous = dir / "previous.bin";
  auto fail = [&](const std::string& what) {
    const std::string why = std::strerror(errno);
    std::error_code ignored;
    fs::remove(tmp, ignored);  // a part-written file would only hold the space a full disk lacks
    throw CheckpointError(tmp.string() + ": " + what + ": " + why);
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot open for writing");
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      fail("write failed");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    fail("fsync failed");
  }
  if (::close(fd) != 0) fail("close failed");
  std::error_code ec;
  if (fs::exists(current, ec)) {
    fs::rename(current, previous, ec);
    if (ec) throw CheckpointError(current.string() + ": cannot rename: " + ec.message());
  }
  fs::rename(tmp, current, ec);
  if (ec) throw CheckpointError(tmp.string() + ": cannot rename: " + ec.message());
  fsyncPath(dir, O_RDONLY | O_DIRECTORY);
}

template <int Dim>
Checkpoint<Dim> readCheckpointFile(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw CheckpointError(file.string() + ": no such file");
  return decode<Dim>(readAll(file), file);
}

bool hasCheckpoint(const fs::path& dir) {
  std::error_code ec;
  return fs::exists(dir / "state.bin", ec) || fs::exists(dir / "previous.bin", ec);
}

template <int Dim>
Checkpoint<Dim> readCheckpoint(const fs::path& dir) {
  std::string first_error;
  for (const char* name : {"state.bin", "previous.bin"}) {
    try {
      return readCheckpointFile<Dim>(dir / name);
    } catch (const CheckpointError& e) {
      if (first_error.empty()) first_error = e.what();
    }
  }
  throw CheckpointError("no usable checkpoint in " + dir.string() + " (" + first_error + ")");
}

template <int Dim>
void checkSameCase(const Checkpoint<Dim>& checkpoint, const CaseConfig& config) {
  const std::string text = checkpointCaseText(config);
  if (text == checkpoint.case_text) return;
  // A checkpoint of an earlier version lacks the keys added since (whose defaults keep the
  // earlier behaviour): read back with this version's defaults, it may be the same case.
  // Explicit values stay as they were written, so a changed one is still refused.
  std::string theirs = checkpoint.case_text;
  try {
    theirs = checkpointCaseText(loadCaseAsRun(checkpoint.case_text, "checkpoint"));
  } catch (const CaseError&) {
    // A key this version does not know: the difference is reported against the stored text.
  }
  if (theirs == text) return;
  std::istringstream a(theirs), b(text);
  std::string la, lb;
  int line = 0;
  while (true) {
    const bool more_a = static_cast<bool>(std::getline(a, la));
    const bool more_b = static_cast<bool>(std::getline(b, lb));
    ++line;
    if (!more_a) la = "(end)";
    if (!more_b) lb = "(end)";
    if (la != lb || (!more_a && !more_b)) break;
  }
  throw CheckpointError("cannot resume: the case differs from the one that wrote " +
                        checkpoint.file.string() + " (case \"" + checkpoint.case_name +
                        "\"): case-as-run line " + std::to_string(line) + " is \"" + lb +
                        "\", the checkpoint's is \"" + la + "\"");
}

template void writeCheckpoint<2>(const fs::path&, const CaseConfig&, const RunState&,
                                 const Particles<2>&, const std::vector<Vec<2>>&,
                                 const CoarseOperatorState&);
template Checkpoint<2> readCheckpointFile<2>(const fs::path&);
template Checkpoint<2> readCheckpoint<2>(const fs::path&);
template void checkSameCase<2>(const Checkpoint<2>&, const CaseConfig&);
template void writeCheckpoint<3>(const fs::path&, const CaseConfig&, const RunState&,
                                 const Particles<3>&, const std::vector<Vec<3>>&,
                                 const CoarseOperatorState&);
template Checkpoint<3> readCheckpointFile<3>(const fs::path&);
template Checkpoint<3> readCheckpoint<3>(const fs::path&);
template void checkSameCase<3>(const Checkpoint<3>&, const CaseConfig&);

}  // namespace greenmps
