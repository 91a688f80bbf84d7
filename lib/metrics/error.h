// The one exception type that crosses the metrics library boundary.
#pragma once

#include <stdexcept>
#include <string>

namespace hdc::metrics {

// Raised for bad evaluation requests: an unknown protocol, an inconsistent parameter, a
// prediction of the wrong type, a frame that failed to evaluate. The message is one readable
// line naming the frame / file / option at fault.
class MetricsError : public std::runtime_error {
 public:
  explicit MetricsError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace hdc::metrics
