// An advisory lock (flock(2)) on a folder for as long as the object lives: two runs writing one
// output folder at once would interleave their journals and outputs. The lock is on the folder
// itself (no lock file is left in it) and is released when the process ends, however it ends.
#pragma once

#include <filesystem>

namespace hdc::core {

class DirectoryLock {
 public:
  // Locks `dir` (an existing folder) exclusively. Throws core::FileError naming it when another
  // open lock holds it ("in use") or it cannot be opened.
  explicit DirectoryLock(const std::filesystem::path& dir);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace hdc::core
