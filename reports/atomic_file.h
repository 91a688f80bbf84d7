// Atomic file output: every report file is written to a temporary file in the same folder and
// renamed over the target, so a reader never sees a half-written table or image.
#pragma once

#include <filesystem>
#include <string_view>

namespace hdc::reports {

// Creates missing parent folders. Throws ReportsError naming the file on failure.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace hdc::reports
