// Atomic output for lib/io: core's mechanism (core/atomic_file.h) with its errors as IoError,
// io's boundary type, naming the target.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "core/atomic_file.h"

namespace hdc::io {

// core::AtomicFile whose failures (creating the folder, the final rename) throw IoError.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  const std::filesystem::path& temp_path() const { return file_.temp_path(); }
  const std::filesystem::path& target() const { return file_.target(); }
  void commit();

 private:
  core::AtomicFile file_;
};

// core::write_file_atomically / core::read_file, throwing IoError.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);
std::string read_file(const std::filesystem::path& path);

}  // namespace hdc::io
