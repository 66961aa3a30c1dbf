// VTU snapshots of the particles and the ParaView collection (.pvd) that lists them.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "mps/particles.hpp"

namespace greenmps {

/// Writes the particles as a VTK UnstructuredGrid of vertex cells (raw appended binary,
/// little-endian, UInt64 header). Point data: velocity (3 comp.), pressure, pnd, kind,
/// surface, body, id. Points always have 3 coordinates (z = 0 in 2D). Atomic: written to a
/// temporary name and renamed.
template <int Dim>
void writeVtu(const std::filesystem::path& path, const Particles<Dim>& particles, double time);

/// The ParaView collection file listing snapshots with their times.
class PvdIndex {
 public:
  explicit PvdIndex(std::filesystem::path path) : path_(std::move(path)) {}
  /// Adds a snapshot (file name relative to the .pvd's folder) and rewrites the index.
  void add(double time, const std::string& file);
  /// Drops entries later than `time` (used when a run resumes).
  void truncateAfter(double time);

 private:
  void write() const;
  std::filesystem::path path_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace greenmps
