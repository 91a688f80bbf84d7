// The TDCNet decoder (`decoder.`) and head (`final.`): MFFM fusion of neighbouring scales, four
// UpSampleBN steps (conv-BN-LeakyReLU x2 with a residual, then ConvTranspose 2x2-BN-ReLU).
#pragma once

#include <string>
#include <vector>

#include "engine/conv.h"

namespace hdc::model {

// MFFM(x, y): s = x + y; a = SA(s) + CA(s); w = sigmoid(sigmoid(PA(interleave(s, a))));
// out = conv1x1(s + w x + (1 - w) y). The double sigmoid is upstream's.
class Mffm {
 public:
  Mffm(WeightSource& w, const std::string& prefix, std::int64_t dim);
  Tensor forward(const Tensor& x, const Tensor& y) const;

 private:
  Conv2d sa_, ca1_, ca2_, pa_, conv_;
};

// 2x2 average pooling, ceil mode: a window cut by the border averages its valid elements
// (exactly AdaptiveAvgPool2d((h/2, w/2)) of upstream for even sizes).
Tensor avg_pool2_ceil(const Tensor& x);

class UpSampleBn {
 public:
  UpSampleBn(WeightSource& w, const std::string& prefix, std::int64_t in, std::int64_t out);
  Tensor forward(const Tensor& x) const;

 private:
  Conv2d conv1_, conv2_;
  ConvTranspose2d up_;
};

class TdcDecoder {
 public:
  TdcDecoder(WeightSource& w, const std::vector<std::int64_t>& dims, std::int64_t width,
             std::int64_t head_width);
  // features: the four fused stage maps; returns the head output (1, 1, out_h, out_w).
  Tensor forward(const std::vector<Tensor>& features, std::int64_t out_h, std::int64_t out_w) const;

 private:
  std::vector<Mffm> mffm_;
  std::vector<UpSampleBn> up_;
  Conv2d final1_, final2_;
};

}  // namespace hdc::model
