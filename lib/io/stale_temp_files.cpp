#include "io/stale_temp_files.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <string>

namespace hdc::io {
namespace {

bool all_digits(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

// The pid of `name` if it is `.<stem>.tmp-<pid>-<n><ext>`, else 0.
long temp_file_pid(const std::string& name, const std::string& stem, const std::string& ext) {
  const std::string head = "." + stem + ".tmp-";
  if (name.size() <= head.size() + ext.size() || name.compare(0, head.size(), head) != 0 ||
      name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
    return 0;
  const std::string middle = name.substr(head.size(), name.size() - head.size() - ext.size());
  const auto dash = middle.find('-');
  if (dash == std::string::npos || !all_digits(middle.substr(0, dash)) ||
      !all_digits(middle.substr(dash + 1)) || dash > 9)
    return 0;
  return std::stol(middle.substr(0, dash));
}

bool process_exists(long pid) {
  if (pid == static_cast<long>(::getpid())) return true;
  // EPERM: it exists but belongs to someone else.
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH;
}

}  // namespace

std::vector<std::filesystem::path> remove_stale_temp_files(const std::filesystem::path& target) {
  std::vector<std::filesystem::path> removed;
  const std::filesystem::path folder =
      target.parent_path().empty() ? std::filesystem::path(".") : target.parent_path();
  const std::string stem = target.stem().string();
  const std::string ext = target.extension().string();
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    std::error_code type_ec;
    if (!entry.is_regular_file(type_ec)) continue;
    const long pid = temp_file_pid(entry.path().filename().string(), stem, ext);
    if (pid <= 0 || process_exists(pid)) continue;
    std::error_code remove_ec;
    if (std::filesystem::remove(entry.path(), remove_ec)) removed.push_back(entry.path());
  }
  return removed;
}

}  // namespace hdc::io
