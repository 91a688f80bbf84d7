// Atomic output: data are written to a temporary file in the target's folder and renamed over the
// target only once complete, so a reader never sees a half-written file.
#pragma once

#include <filesystem>
#include <string_view>

namespace hdc::io {

// A temporary path beside `target` (same folder, same extension, so format-by-extension writers
// such as OpenImageIO pick the right codec). commit() renames it over the target; if the object
// is destroyed without commit() the temporary file is removed.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  // Renames the temporary file over the target. Throws IoError naming the target on failure.
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// Writes `content` to `path` atomically (creating parent folders). Throws IoError.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Reads a whole file. Throws IoError naming it if it is missing or unreadable.
std::string read_file(const std::filesystem::path& path);

}  // namespace hdc::io
