// The one exception type that crosses the metrics library boundary.
#pragma once

#include "core/error.h"
#include <string>

namespace hdc::metrics {

// Raised for bad evaluation requests: an unknown protocol, an inconsistent parameter, a
// prediction of the wrong type, a frame that failed to evaluate. The message is one readable
// line naming the frame / file / option at fault.
class MetricsError : public hdc::Error {
 public:
  explicit MetricsError(const std::string& what) : hdc::Error(what) {}
};

}  // namespace hdc::metrics
