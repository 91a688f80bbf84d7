// DFNet, the TransCG baseline (module names of TransCG's models/DFNet.py, current version: DUC
// upsampling, 1x1 final conv, no final ReLU). Dense blocks see the depth map subsampled by
// nearest neighbour (every 2nd pixel) at each scale.
#pragma once

#include <string>
#include <vector>

#include "model/conv.h"
#include "model/network.h"

namespace hdc::model {

// L layers of [1x1 conv -> BN -> ReLU -> 3x3 conv -> BN -> ReLU]; layer i sees the block input
// and every earlier layer's output; the block returns the last layer's k channels.
class DenseBlock {
 public:
  DenseBlock(WeightSource& w, const std::string& prefix, std::int64_t in, std::int64_t layers,
             std::int64_t k);
  Tensor forward(const Tensor& x) const;

 private:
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
