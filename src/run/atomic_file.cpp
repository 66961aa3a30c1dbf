// Whole files written atomically (a temporary file renamed over the target).
#include "run/atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace greenmps {

namespace fs = std::filesystem;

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

void writeTextFile(const std::filesystem::path& path, const std::string& text) {
  writeAtomically(path, [&](std::ostream& out) { out << text; });
}

}  // namespace greenmps
