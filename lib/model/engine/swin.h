// The Swin Transformer RGB-D branch of TDCNet/HDCNet (`encoder.`): patch embedding, four stages
// of (shifted) window attention blocks with patch merging at the start of stages 2-4, each
// stage's raw output returned as a (1, C, H, W) map.
#pragma once

#include <string>
#include <vector>

#include "engine/attention.h"
#include "engine/conv.h"
#include "engine/linear.h"

namespace hdc::model {

struct SwinConfig {
  std::int64_t in_chans = 4, patch_size = 2, embed_dim = 24, window_size = 7, mlp_ratio = 4;
  std::vector<int> depths{2, 2, 6, 2}, num_heads{3, 6, 12, 24};
};

// One transformer block; odd blocks of a stage shift their windows by window/2.
class SwinBlock {
 public:
  SwinBlock(WeightSource& w, const std::string& prefix, std::int64_t dim, std::int64_t heads,
            std::int64_t window, std::int64_t shift, std::int64_t mlp_ratio);
  void forward(Matrix& x, std::int64_t h, std::int64_t w) const;  // in place, x (h*w, dim)

 private:
  std::int64_t window_, shift_;
  LayerNorm norm1_, norm2_;
  WindowAttention attn_;
  Linear fc1_, fc2_;
};

// 2x2 neighbourhoods [0::2,0::2], [1::2,0::2], [0::2,1::2], [1::2,1::2] -> LN(4C) -> Linear(4C,
// 2C).
class PatchMerging {
 public:
  PatchMerging(WeightSource& w, const std::string& prefix, std::int64_t dim);
  // x (h*w, dim) -> (ceil(h/2)*ceil(w/2), 2*dim); h, w are updated. Odd sizes are zero-padded.
  Matrix forward(const Matrix& x, std::int64_t& h, std::int64_t& w) const;
  static Matrix gather(const Matrix& x, std::int64_t h, std::int64_t w);  // the 4C tokens

 private:
  LayerNorm norm_;
  Linear reduction_;
};

class SwinEncoder {
 public:
  SwinEncoder(WeightSource& w, const std::string& prefix, const SwinConfig& config);
  std::vector<Tensor> forward(const Tensor& x) const;

 private:
  SwinConfig config_;
  Conv2d patch_proj_;
  LayerNorm patch_norm_;
  std::vector<std::vector<SwinBlock>> stages_;
  std::vector<PatchMerging> merges_;  // before stages 1..3 (0-based)
};

}  // namespace hdc::model
