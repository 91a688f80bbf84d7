// What every architecture offers the runner: rgb (1, 3, H, W), depth (1, 1, H, W) -> (1, 1, H, W).
#pragma once

#include <cstdint>

#include "model/tensor.h"

namespace hdc::model {

class Network {
 public:
  virtual ~Network() = default;
  virtual Tensor forward(const Tensor& rgb, const Tensor& depth) const = 0;
  // The smallest height and width the architecture runs on, and why (for the error message).
  virtual std::int64_t min_input_size() const { return 1; }
  virtual const char* min_input_reason() const { return ""; }
};

}  // namespace hdc::model
