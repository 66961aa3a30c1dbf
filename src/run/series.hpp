// A probe's time series: one CSV file, written row by row.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace greenmps {

/// One CSV time series: header "time [s],name [unit],...", one row per sample, flushed as
/// written so that a crash loses nothing already sampled. Numbers use "%.10g" so output is
/// byte-identical for identical values.
class SeriesWriter {
 public:
  SeriesWriter(const std::filesystem::path& path, const std::vector<std::string>& columns);
  ~SeriesWriter();
  SeriesWriter(const SeriesWriter&) = delete;
  SeriesWriter& operator=(const SeriesWriter&) = delete;
  SeriesWriter(SeriesWriter&& other) noexcept;
  SeriesWriter& operator=(SeriesWriter&&) = delete;
  /// Writes a row; values.size() must equal columns.size().
  void write(double time, const std::vector<double>& values);

 private:
  std::FILE* file_ = nullptr;
  std::size_t columns_ = 0;
  std::filesystem::path path_;  // for the error that names it
};

/// What a series file holds, read back from it (so that a resumed run counts the rows an
/// earlier segment wrote): its rows, the last row's time, and whether every value after the
/// time column is 0, as a probe that read nothing all run writes. Throws if unreadable.
struct SeriesReadback {
  std::size_t rows = 0;
  double last_time = 0.0;
  bool all_zero = true;
};
SeriesReadback readBackSeries(const std::filesystem::path& path);

}  // namespace greenmps
