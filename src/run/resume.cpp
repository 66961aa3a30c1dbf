// Resuming a run folder: see resume.hpp.
#include "run/resume.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

#include "run/checkpoint.hpp"
#include "run/probes.hpp"
#include "run/provenance.hpp"

namespace greenmps {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

/// The rows 1..rows of `source` (the series file `path` or its .resume copy), each parsed
/// into its values, after the checks of reopenSeries.
std::vector<std::vector<double>> readKeptRows(const fs::path& source, const fs::path& path,
                                              const std::vector<std::string>& columns,
                                              std::int64_t rows) {
  std::ifstream in(source, std::ios::binary);
  if (!in) throw CheckpointError("cannot resume: " + path.string() + " cannot be read (missing?)");
  std::stringstream text;
  text << in.rdbuf();
  const std::vector<std::string> lines = splitLines(text.str());
  std::string header = "time [s]";
  for (const auto& c : columns) header += "," + c;
  if (lines.empty() || lines[0] != header)
    throw CheckpointError("cannot resume: " + path.string() + " has another header than \"" +
                          header + "\"");
  if (static_cast<std::int64_t>(lines.size()) - 1 < rows)
    throw CheckpointError("cannot resume: " + path.string() + " has " +
                          std::to_string(lines.size() - 1) + " rows, the checkpoint needs " +
                          std::to_string(rows));
  std::vector<std::vector<double>> kept;
  kept.reserve(static_cast<std::size_t>(rows));
  for (std::int64_t k = 1; k <= rows; ++k) {
    const std::string& line = lines[static_cast<std::size_t>(k)];
    std::vector<double> values;
    std::string formatted;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) {
      values.push_back(std::strtod(cell.c_str(), nullptr));
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.10g", values.back());
      formatted += (formatted.empty() ? "" : ",") + std::string(buf);
    }
    if (formatted != line || values.size() != columns.size() + 1)
      throw CheckpointError("cannot resume: " + path.string() + " row " + std::to_string(k) +
                            " does not read back exactly: \"" + line + "\"");
    kept.push_back(std::move(values));
  }
  return kept;
}

fs::path resumeBackup(const fs::path& path) {
  fs::path backup = path;
  backup += ".resume";
  return backup;
}

}  // namespace

void checkSeriesResumable(const fs::path& path, const std::vector<std::string>& columns,
                          std::int64_t rows) {
  const fs::path backup = resumeBackup(path);
  std::error_code ec;
  readKeptRows(fs::exists(backup, ec) ? backup : path, path, columns, rows);
}

SeriesWriter reopenSeries(const fs::path& path, const std::vector<std::string>& columns,
                          std::int64_t rows) {
  const fs::path backup = resumeBackup(path);
  std::error_code ec;
  if (!fs::exists(backup, ec)) {
    fs::rename(path, backup, ec);
    if (ec)
      throw CheckpointError("cannot resume: " + path.string() + ": cannot rename: " + ec.message());
  }
  const std::vector<std::vector<double>> kept = readKeptRows(backup, path, columns, rows);
  SeriesWriter writer(path, columns);
  for (const auto& row : kept) {
    writer.write(row.front(), std::vector<double>(row.begin() + 1, row.end()));
  }
  fs::remove(backup, ec);
  return writer;
}

namespace {

/// checkSeriesResumable on every probe's series, for the rows `checkpoint` had written.
template <int Dim>
void checkEverySeries(const fs::path& dir, const CaseConfig& config,
                      const Checkpoint<Dim>& checkpoint) {
  for (const auto& pc : config.probes) {
    const auto probe = createProbe<Dim>(pc, config);
    checkSeriesResumable(dir / "series" / (pc.name + ".csv"), probe->columns(),
                         checkpoint.state.samples);
  }
}

}  // namespace

template <int Dim>
Checkpoint<Dim> checkpointToResume(const fs::path& dir, const CaseConfig& config,
                                   std::string* fallback) {
  const fs::path folder = dir / "checkpoint";
  if (!hasCheckpoint(folder))
    throw CheckpointError(dir.string() + " has no checkpoint to resume from (the run stopped " +
                          "before its first, or none was written): --overwrite starts it again");
  Checkpoint<Dim> newest = readCheckpoint<Dim>(folder);
  checkSameCase(newest, config);
  try {
    checkEverySeries(dir, config, newest);
    return newest;
  } catch (const CheckpointError& problem) {
    // After a power cut the series may end before the newest checkpoint (only checkpoints
    // are fsync'ed); the one before it may still fit them.
    const fs::path previous = folder / "previous.bin";
    if (newest.file == previous) throw;
    Checkpoint<Dim> older;
    try {
      older = readCheckpointFile<Dim>(previous);
      checkSameCase(older, config);
      checkEverySeries(dir, config, older);
    } catch (const CheckpointError&) {
      throw problem;
    }
    *fallback = "the series end before " + newest.file.string() + " (" + problem.what() +
                "): resumed from " + previous.string() +
                " at t = " + std::to_string(older.state.time) + " s instead";
    return older;
  }
}

bool holdsRun(const fs::path& dir) {
  std::error_code ec;
  return fs::exists(dir / "provenance.json", ec);
}

void refuseOrClearEarlierRun(const fs::path& dir, bool overwrite) {
  if (!holdsRun(dir)) return;
  if (!overwrite) {
    const std::string status = runStatus(dir);
    const bool resumable = hasCheckpoint(dir / "checkpoint");
    throw CheckpointError(dir.string() + " holds a run already (status " +
                          (status.empty() ? "?" : status) +
                          (resumable ? ", with a checkpoint" : "") +
                          "): " + (resumable ? "--resume continues it, " : "") +
                          "--overwrite replaces it, or --out names another folder");
  }
  std::error_code ec;
  for (const char* sub : {"series", "vtk", "checkpoint"}) fs::remove_all(dir / sub, ec);
  fs::remove(dir / "provenance.json", ec);
}

void removeSnapshotsFrom(const fs::path& vtk, std::int64_t from) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(vtk, ec)) {
    const std::string name = entry.path().filename().string();
    long index = -1;
    char tail[8] = {0};
    if (std::sscanf(name.c_str(), "particles_%ld.vt%1s", &index, tail) == 2 && index >= from)
      fs::remove(entry.path(), ec);
  }
}

template Checkpoint<2> checkpointToResume<2>(const fs::path&, const CaseConfig&, std::string*);

}  // namespace greenmps
