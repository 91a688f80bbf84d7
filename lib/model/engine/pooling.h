// Pooling over feature maps (1, C, H, W).
#pragma once

#include <vector>

#include "model/tensor.h"

namespace hdc::model {

// nn.AdaptiveAvgPool2d((oh, ow)): bin i covers [floor(i*H/oh), ceil((i+1)*H/oh)).
Tensor adaptive_avg_pool(const Tensor& x, std::int64_t oh, std::int64_t ow);
// nn.AvgPool2d(k, stride k) (no padding, floor mode).
Tensor avg_pool(const Tensor& x, std::int64_t k);
// nn.MaxPool2d(k, stride, padding) (padding acts as -inf, floor mode).
Tensor max_pool(const Tensor& x, std::int64_t k, std::int64_t stride, std::int64_t padding);
// Mean over H, W per channel (AdaptiveAvgPool2d(1)).
std::vector<float> global_avg_pool(const Tensor& x);
// Mean and max over channels -> (1, 1, H, W) each.
Tensor channel_mean(const Tensor& x);
Tensor channel_max(const Tensor& x);

}  // namespace hdc::model
