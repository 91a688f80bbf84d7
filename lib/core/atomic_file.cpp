#include "core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <system_error>

#include "core/file_error.h"

namespace hdc::core {
namespace fs = std::filesystem;
namespace {

fs::path temp_path_for(const fs::path& target) {
  static std::atomic<unsigned long> counter{0};
  const std::string tag = ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  // "x.png" -> ".x.tmp-123-0.png". (Built with append: GCC 12 warns falsely (-Wrestrict) on
  // "." + std::string.)
  std::string name(1, '.');
  name.append(target.stem().string()).append(tag).append(target.extension().string());
  return target.parent_path() / name;
}

// fsync(2) of a file or folder; false where it cannot be opened or flushed.
bool sync_path(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return false;
  const bool synced = ::fsync(fd) == 0;
  return ::close(fd) == 0 && synced;
}

}  // namespace

AtomicFile::AtomicFile(fs::path target)
    : target_(std::move(target)), temp_(temp_path_for(target_)) {
  if (!target_.parent_path().empty()) {
    std::error_code ec;
    fs::create_directories(target_.parent_path(), ec);
    if (ec) throw FileError(target_.string(), "cannot create folder: " + ec.message());
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
}

void AtomicFile::commit() {
  // Data on disk before the name: a crash after the rename never leaves an empty or torn file
  // under the final name (and a completion marker written later never vouches for one).
  if (!sync_path(temp_, O_RDONLY))
    throw FileError(target_.string(), "cannot flush the finished file to disk");
  std::error_code ec;
  fs::rename(temp_, target_, ec);
  if (ec)
    throw FileError(target_.string(), "cannot move finished file into place: " + ec.message());
  committed_ = true;
  // The rename itself is durable once the folder is flushed.
  const fs::path folder = target_.parent_path().empty() ? fs::path(".") : target_.parent_path();
  if (!sync_path(folder, O_RDONLY | O_DIRECTORY))
    throw FileError(target_.string(), "cannot flush its folder to disk");
}

void write_file_atomically(const fs::path& path, std::string_view content) {
  AtomicFile file(path);
  std::FILE* out = std::fopen(file.temp_path().c_str(), "wb");
  if (!out) throw FileError(path.string(), "cannot open for writing");
  const bool written = std::fwrite(content.data(), 1, content.size(), out) == content.size();
  const bool flushed = std::fflush(out) == 0;
  const bool closed = std::fclose(out) == 0;
  if (!written || !flushed || !closed) throw FileError(path.string(), "write failed (disk full?)");
  file.commit();
}

std::string read_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw FileError(path.string(), "file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path.string(), "cannot open for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw FileError(path.string(), "read failed");
  return buffer.str();
}

}  // namespace hdc::core
