// The depth branch of TDCNet/HDCNet (`resnet.`): ResNet-18 layout of BasicBlocks on the
// 1-channel depth map, 7x7 stride-2 stem of fixed width 64, no max-pool, stage strides 1/2/2/2.
#pragma once

#include <string>
#include <vector>

#include "engine/conv.h"

namespace hdc::model {

class BasicBlock {
 public:
  BasicBlock(WeightSource& w, const std::string& prefix, std::int64_t in, std::int64_t out,
             std::int64_t stride);
  Tensor forward(const Tensor& x) const;
  // The same on a blocked map (onednn::MapLayout::Blocked) of h x w pixels, returning a blocked
  // map and its size: a stage's blocks pass blocked maps to each other without reorders.
  Tensor forward_blocked(const Tensor& x, std::int64_t& h, std::int64_t& w) const;
  std::int64_t out_channels() const { return conv2_.spec().out; }

 private:
  Conv2d conv1_, conv2_;  // BatchNorms folded in
  bool has_downsample_ = false;
  Conv2d downsample_;
};

class DepthResNet {
 public:
  static constexpr std::int64_t kStemWidth = 64;  // fixed upstream, independent of the widths
  DepthResNet(WeightSource& w, const std::string& prefix, const std::vector<int>& widths,
              const std::vector<int>& blocks);
  std::vector<Tensor> forward(const Tensor& depth) const;  // one map per stage

 private:
  Conv2d stem_;
  std::vector<std::vector<BasicBlock>> layers_;
};

}  // namespace hdc::model
