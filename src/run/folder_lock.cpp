// The folder lock: see folder_lock.hpp.
#include "run/folder_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "run/checkpoint.hpp"

namespace greenmps {

int FolderLock::open(const std::filesystem::path& folder, const std::string& name) {
  std::filesystem::create_directories(folder);
  const std::filesystem::path lock = folder / name;
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw CheckpointError("cannot lock " + folder.string() + ": " + lock.string() + ": " +
                          std::strerror(errno));
  }
  return fd;
}

FolderLock::FolderLock(const std::filesystem::path& folder, const std::string& name, Wait) {
  fd_ = open(folder, name);
  int r = 0;
  while ((r = ::flock(fd_, LOCK_EX)) != 0 && errno == EINTR) {
  }
  if (r != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    throw CheckpointError("cannot lock " + (folder / name).string() + ": " + why);
  }
}

FolderLock::FolderLock(const std::filesystem::path& folder, const std::string& name,
                       const std::string& what, const std::string& hint) {
  fd_ = open(folder, name);
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {0};
    const ssize_t n = ::pread(fd_, pid, sizeof pid - 1, 0);
    std::string who = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : "?";
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    ::close(fd_);
    fd_ = -1;
    throw CheckpointError(folder.string() + " is in use by another greenmps " + what +
                          " (process " + who + "): " + hint);
  }
  // The pid only serves the message above; the lock holds without it.
  const std::string text = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t written = ::pwrite(fd_, text.data(), text.size(), 0);
  }
}

bool FolderLock::heldByAnother(const std::filesystem::path& folder, const std::string& name) {
  const int fd = ::open((folder / name).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // releases the shared lock if it was taken
  return held;
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace greenmps
