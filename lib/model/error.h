// The one exception type that crosses the model library boundary.
#pragma once

#include "core/error.h"
#include <string>

namespace hdc::model {

// Raised for every problem with a weights file (unreadable, wrong format, missing or mis-shaped
// tensor, missing config field) and for inputs the network cannot run on. The message is one
// line naming the file and the tensor or field concerned.
class ModelError : public hdc::Error {
 public:
  explicit ModelError(const std::string& what) : hdc::Error(what) {}
};

}  // namespace hdc::model
