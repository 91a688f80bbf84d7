// Atomic file output for the reports (core/atomic_file.h: a temporary file renamed over the
// target), so a reader never sees a half-written table or image.
#pragma once

#include <filesystem>
#include <string_view>

namespace hdc::reports {

// core::write_file_atomically, its failures as ReportsError naming the file.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace hdc::reports
