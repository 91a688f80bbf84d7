// What every architecture offers the runner: rgb (1, 3, H, W), depth (1, 1, H, W) -> (1, 1, H, W).
#pragma once

#include "model/tensor.h"

namespace hdc::model {

class Network {
 public:
  virtual ~Network() = default;
  virtual Tensor forward(const Tensor& rgb, const Tensor& depth) const = 0;
};

}  // namespace hdc::model
