// Small helpers shared by every test program.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace hdc::test {

// ../shared/fixtures/<relative> if it exists, else nullopt (the caller then GTEST_SKIPs with a
// message naming what is missing).
std::optional<std::filesystem::path> shared_fixture(const std::string& relative);

// Root of the source tree (for tools/ scripts and committed golden files).
std::filesystem::path source_dir();

// The Debian python3 found at configure time, and the built hdc-eval binary.
std::string python3();
std::string hdc_eval_exe();
// hdc_eval_exe() in single quotes, to start a shell command line with.
std::string hdc_eval_command();

// The whole file's bytes ("" where it cannot be read).
std::string read_text(const std::filesystem::path& path);

// Runs a shell command, returns its exit status; stdout+stderr are captured into `output`.
int run_command(const std::string& command, std::string* output = nullptr);

// A fresh empty directory under the system temp dir, removed when the object goes away.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

}  // namespace hdc::test
