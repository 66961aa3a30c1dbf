// Resuming a run folder: see resume.hpp.
#include "resume.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

#include "checkpoint.hpp"

namespace greenmps {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace

SeriesWriter reopenSeries(const fs::path& path, const std::vector<std::string>& columns,
                          std::int64_t rows) {
  fs::path backup = path;
  backup += ".resume";
  std::error_code ec;
  if (!fs::exists(backup, ec)) {
    fs::rename(path, backup, ec);
    if (ec)
      throw CheckpointError("cannot resume: " + path.string() + ": cannot rename: " + ec.message());
  }
  std::ifstream in(backup, std::ios::binary);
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
  SeriesWriter writer(path, columns);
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
    const double t = values.front();
    values.erase(values.begin());
    writer.write(t, values);
  }
  fs::remove(backup, ec);
  return writer;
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

}  // namespace greenmps
