// The one exception type that crosses the reports library boundary.
#pragma once

#include "core/error.h"
#include <string>

namespace hdc::reports {

// Raised for unreadable or malformed evaluation folders (summary.json, per_frame.csv, ...), bad
// options and failed writes. The message names the file (and row/field where known).
class ReportsError : public hdc::Error {
 public:
  ReportsError(const std::string& file, const std::string& what);
  explicit ReportsError(const std::string& what);
};

}  // namespace hdc::reports
