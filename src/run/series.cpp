// CSV time series: written row by row and flushed, read back for a resumed run.
#include "run/series.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <utility>

#include "run/atomic_file.hpp"

namespace greenmps {

namespace {

std::string formatNumber(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}

}  // namespace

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

}  // namespace greenmps
