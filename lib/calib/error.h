// The one exception type that crosses the calib library boundary.
#pragma once

#include "core/error.h"
#include <string>

namespace hdc::calib {

// Raised for inputs the checks cannot work on at all (mismatched image sizes, wrong pixel types,
// unusable intrinsics) and for report files that cannot be written. Frames that are merely poor
// (too few valid pixels, no edges) are not errors: their checks report `insufficient`.
class CalibError : public hdc::Error {
 public:
  explicit CalibError(const std::string& what) : hdc::Error(what) {}
};

}  // namespace hdc::calib
