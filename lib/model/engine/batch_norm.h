// Inference-mode BatchNorm as a per-channel affine map y = scale * x + shift, folded into the
// preceding convolution when the network is built.
#pragma once

#include <string>
#include <vector>

#include "engine/weight_source.h"

namespace hdc::model {

struct BatchNorm {
  std::vector<float> scale;
  std::vector<float> shift;

  // scale = gamma / sqrt(var + eps), shift = beta - mean * scale (computed in double).
  static BatchNorm from_statistics(const std::vector<float>& gamma, const std::vector<float>& beta,
                                   const std::vector<float>& mean, const std::vector<float>& var,
                                   double eps);
  // Reads <module>.weight/.bias/.running_mean/.running_var and eps from config bn_eps.<module>.
  static BatchNorm load(WeightSource& w, const std::string& module, std::int64_t channels);
};

}  // namespace hdc::model
