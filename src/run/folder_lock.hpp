// An advisory lock on a folder: one greenmps process at a time writes a run folder (or runs a
// study's members). flock() on a file in the folder, held while the object lives and released
// by the kernel when the process ends in any way, so a killed process leaves no stale lock.
#pragma once

#include <filesystem>
#include <string>

namespace greenmps {

/// The lock a run holds on its folder (run.cpp), which a study reads to see a member running.
inline constexpr const char* kRunFolderLock = ".greenmps.lock";

class FolderLock {
 public:
  /// Creates `folder` if needed and locks `folder/name`; the lock file holds this process's
  /// id. Throws CheckpointError "FOLDER is in use by another greenmps WHAT (process N): HINT"
  /// when another process holds it, or naming the file when it cannot be opened.
  FolderLock(const std::filesystem::path& folder, const std::string& name, const std::string& what,
             const std::string& hint);
  /// Waits for the lock `folder/name` instead of refusing (for a short write by processes
  /// that run side by side, e.g. Slurm array tasks updating their study's manifest).
  struct Wait {};
  FolderLock(const std::filesystem::path& folder, const std::string& name, Wait);
  ~FolderLock();

  /// Whether a process holds the lock `folder/name` now (a run going in a run folder); false
  /// when the file is missing or nobody holds it.
  static bool heldByAnother(const std::filesystem::path& folder, const std::string& name);
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int open(const std::filesystem::path& folder, const std::string& name);
  int fd_ = -1;
};

}  // namespace greenmps
