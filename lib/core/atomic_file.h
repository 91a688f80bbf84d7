// Atomic output, the one mechanism every library writes files with: data go to a temporary file
// in the target's folder and are renamed over the target only once complete, so a reader never
// sees a half-written file and an interrupted write leaves the old file (or none) in place.
// Errors are core::FileError naming the target.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace hdc::core {

// A temporary path beside `target`: ".<stem>.tmp-<pid>-<n><extension>" in the same folder (the
// extension last, so format-by-extension writers such as OpenImageIO pick the right codec; pid
// and a per-process counter, so concurrent writers never share a temporary file). Missing
// parent folders are created. commit() flushes the temporary file to disk (fsync), renames it over
// the target and flushes the folder; if the object is destroyed without commit() the temporary
// file is removed.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

// Writes `content` to `path` atomically (creating parent folders).
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Reads a whole file (FileError naming it if it is missing or unreadable).
std::string read_file(const std::filesystem::path& path);

}  // namespace hdc::core
