#include "reports/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <string>
#include <system_error>

#include "reports/error.h"

namespace hdc::reports {

void write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) throw ReportsError(path.string(), "cannot create folder: " + ec.message());
  }
  // A unique temp name per process and call: concurrent writers never share a temp file.
  static std::atomic<unsigned> counter{0};
  std::string name = ".";
  name += path.filename().string();
  name += ".tmp.";
  name += std::to_string(::getpid());
  name += '.';
  name += std::to_string(counter++);
  const fs::path temp = path.parent_path() / name;
  std::FILE* file = std::fopen(temp.c_str(), "wb");
  if (!file) throw ReportsError(temp.string(), "cannot open for writing");
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
  const bool flushed = std::fflush(file) == 0;
  const bool closed = std::fclose(file) == 0;
  if (!written || !flushed || !closed) {
    fs::remove(temp, ec);
    throw ReportsError(path.string(), "write failed (disk full?)");
  }
  fs::rename(temp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw ReportsError(path.string(), "cannot rename temporary file into place: " + ec.message());
  }
}

}  // namespace hdc::reports
