// Leftovers of writers that were killed before they could commit: the temporary files that
// io/atomic_file.h names `.<stem>.tmp-<pid>-<n><ext>` beside their target.
#pragma once

#include <filesystem>
#include <vector>

namespace hdc::io {

// Removes the temporary files of `target` (same folder, stem and extension) whose writing
// process no longer exists on this machine; a live process's file (this one's included) is left
// alone. Returns the files removed. Never throws: an unremovable leftover is no reason to fail.
std::vector<std::filesystem::path> remove_stale_temp_files(const std::filesystem::path& target);

}  // namespace hdc::io
