#include "reports/atomic_file.h"

#include "core/atomic_file.h"
#include "core/file_error.h"
#include "reports/error.h"

namespace hdc::reports {

void write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  try {
    core::write_file_atomically(path, bytes);
  } catch (const core::FileError& e) {
    throw ReportsError(e.file(), e.problem());
  }
}

}  // namespace hdc::reports
