// Whole files written atomically: a reader, a crash or a full disk never sees half a file.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace greenmps {

/// strerror(errno), for the messages that name a file.
std::string errnoText();

/// Writes `path` through `fill` into "path.tmp", then renames it over `path`, so that a reader
/// (or a crash) never sees a half-written file. Throws std::runtime_error naming the file.
void writeAtomically(const std::filesystem::path& path,
                     const std::function<void(std::ostream&)>& fill);

/// Writes `text` to `path` atomically (a temporary file renamed over it): a full disk or a
/// crash leaves the earlier file whole. Throws std::runtime_error naming the file.
void writeTextFile(const std::filesystem::path& path, const std::string& text);

}  // namespace greenmps
