// Append-only line files that survive a kill: the journals of resumable runs. Lines are
// appended and flushed to disk (fsync) before the call returns; a process killed while
// appending leaves at most one torn last line, which reading drops.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace hdc::core {

// Appends `text` (whole lines, each ending in '\n') to `path`, creating it, and makes it
// durable before returning. Throws FileError naming the file.
void append_lines_durably(const std::filesystem::path& path, std::string_view text);

// The complete lines of `path` (without their '\n'; empty lines kept), in order. A torn last
// line (no '\n') is dropped and cut off the file, so the next append starts on a fresh line.
// A missing file has no lines. Throws FileError naming the file.
std::vector<std::string> read_complete_lines(const std::filesystem::path& path);

}  // namespace hdc::core
