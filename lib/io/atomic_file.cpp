#include "io/atomic_file.h"

#include "core/file_error.h"
#include "io/error.h"

namespace hdc::io {

AtomicFile::AtomicFile(std::filesystem::path target) try : file_(std::move(target)) {
} catch (const core::FileError& e) {
  throw IoError(e.file(), e.problem());
}

void AtomicFile::commit() {
  try {
    file_.commit();
  } catch (const core::FileError& e) {
    throw IoError(e.file(), e.problem());
  }
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content) {
  try {
    core::write_file_atomically(path, content);
  } catch (const core::FileError& e) {
    throw IoError(e.file(), e.problem());
  }
}

std::string read_file(const std::filesystem::path& path) {
  try {
    return core::read_file(path);
  } catch (const core::FileError& e) {
    throw IoError(e.file(), e.problem());
  }
}

}  // namespace hdc::io
