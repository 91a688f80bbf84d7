// Checks on paths given by a user, made before any work so that the problem is reported as what
// it is (and at once), not as a decoder's or a JSON library's failure later on.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace hdc::io {

// Throws IoError naming `path`: "file not found" when nothing is there, "not a regular file (a
// directory | a FIFO | a device | a socket)" when something else is (opening a FIFO would block).
void require_regular_file(const std::filesystem::path& path);

// True if `text` is valid UTF-8 (what every JSON output needs).
bool is_utf8(std::string_view text);

// Throws IoError naming `path` (its invalid bytes shown as \xNN) when it is not valid UTF-8:
// Linux allows any byte in a file name, but summary.json and run.json record the paths and JSON
// holds only UTF-8. `role` says which path it is ("dataset root", "OUTDIR", ...).
void require_utf8_path(const std::filesystem::path& path, const std::string& role);

// `text` with every byte that is not part of valid UTF-8 written as \xNN (for messages).
std::string escape_invalid_utf8(std::string_view text);

}  // namespace hdc::io
