// DFNet, the TransCG baseline (module names of TransCG's models/DFNet.py, current version: DUC
// upsampling, 1x1 final conv, no final ReLU). Dense blocks see the depth map subsampled by
// nearest neighbour (every 2nd pixel) at each scale.
#pragma once

#include <string>
#include <vector>

#include "engine/conv.h"
#include "engine/network.h"

namespace hdc::model {

// L layers of [1x1 conv -> BN -> ReLU -> 3x3 conv -> BN -> ReLU]; layer i sees the block input
// and every earlier layer's output; the block returns the last layer's k channels.
// The concatenations are one map that grows, in oneDNN's blocked layout (onednn::MapLayout): the
// block input fills its first blocks, each layer's output is written straight into the next
// whole blocks, and each layer's 1x1 convolution reads the prefix of blocks that is its input.
// Nothing is copied or reordered per layer; the price is the zero channels that pad each part to
// a whole block, met by zero columns in the 1x1 weights (a few more multiply-adds).
class DenseBlock {
 public:
  DenseBlock(WeightSource& w, const std::string& prefix, std::int64_t in, std::int64_t layers,
             std::int64_t k);
  // From a blocked map of grown_channels() x H x W floats whose first
  // input_channels() channels (their padding zero) hold the input; the block writes the rest.
  // Returns the last layer's output, blocked (onednn::blocked_channels(k) channels).
  Tensor run(Tensor& grown, std::int64_t h, std::int64_t w) const;
  std::int64_t input_channels() const { return in_; }
  std::int64_t output_channels() const { return k_; }
  // Blocked channels of the grown map: the input and every layer's output but the last.
  std::int64_t grown_channels() const { return bottleneck_.back().spec().in; }

 private:
  std::int64_t in_ = 0, k_ = 0;
  std::vector<Conv2d> bottleneck_, conv_;
};

// F.interpolate(scale_factor=0.5, mode='nearest'): out[i, j] = in[2i, 2j].
Tensor nearest_half(const Tensor& x);

class DfNet : public Network {
 public:
  explicit DfNet(WeightSource& w);
  Tensor forward(const Tensor& rgb, const Tensor& depth) const override;

 private:
  struct Stage {
    Conv2d conv1;
    DenseBlock dense;
    Conv2d conv2;
  };
  Stage stage(WeightSource& w, const std::string& name, std::int64_t in,
              std::int64_t last_stride) const;
  Tensor run(const Stage& s, const Tensor& h, const Tensor& d) const;
  Tensor run_up(const Stage& s, const Tensor& h, const Tensor& d) const;

  std::int64_t hidden_ = 64, layers_ = 5, k_ = 12;
  Conv2d first_, final1_, final2_;
  std::vector<Stage> down_;  // dense1s, dense1, dense2s, dense2, dense3s, dense3, dense4
  std::vector<Stage> up_;    // updense1..4: conv, dense block, DUC conv (pixel shuffle after)
};

}  // namespace hdc::model
