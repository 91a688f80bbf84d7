// The list of registered dataset readers (io/dataset_registry.h): one line per reader. Each
// registration is defined in its reader's own file; a list, not self-registering statics, since
// the linker leaves out of a static library the objects nothing refers to.
#include "io/dataset_registry.h"

namespace hdc::io {
namespace detail {

// Defined in transcg_dataset.cpp, cleargrasp_dataset.cpp and dreds_dataset.cpp.
const DatasetReaderInfo& transcg_reader();
const DatasetReaderInfo& cleargrasp_reader();
const DatasetReaderInfo& dreds_reader();
const DatasetReaderInfo& std_reader();

}  // namespace detail

const std::vector<DatasetReaderInfo>& dataset_readers() {
  static const std::vector<DatasetReaderInfo> readers = {
      detail::transcg_reader(),
      detail::cleargrasp_reader(),
      detail::dreds_reader(),
      detail::std_reader(),
  };
  return readers;
}

}  // namespace hdc::io
