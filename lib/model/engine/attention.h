// Scaled dot-product attention: Swin's window attention (relative position bias, optional
// shifted-window mask) and plain multi-head self-attention (nn.MultiheadAttention).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "engine/linear.h"

namespace hdc::model {

// softmax(q k^T * scale + bias + mask) v for every head and every group of `group` consecutive
// rows (a window). qkv (rows, 3C) holds [q | k | v], head h in columns [h*d, (h+1)*d) of each.
// bias: (heads, group, group) or empty; mask: (rows/group, group, group) or empty.
Matrix attend(const Matrix& qkv, std::int64_t heads, std::int64_t group,
              std::span<const float> bias, std::span<const float> mask);

// Swin WindowAttention: qkv (with bias) -> attention with relative position bias -> proj.
class WindowAttention {
 public:
  WindowAttention() = default;
  WindowAttention(WeightSource& w, const std::string& prefix, std::int64_t dim, std::int64_t heads,
                  std::int64_t window);
  // windows: (num_windows * window^2, dim), window after window; mask as in attend().
  Matrix forward(const Matrix& windows, std::span<const float> mask) const;

 private:
  std::int64_t heads_ = 1, tokens_ = 1;
  Linear qkv_, proj_;
  std::vector<float> bias_;  // (heads, N, N) gathered from the table once
};

// index[i * N + j] into the ((2w-1)^2, heads) table for tokens i, j of a w x w window.
std::vector<std::int64_t> relative_position_index(std::int64_t window);

// nn.MultiheadAttention(dim, heads) used as self-attention on (L, dim) tokens.
class MultiHeadAttention {
 public:
  MultiHeadAttention() = default;
  MultiHeadAttention(WeightSource& w, const std::string& prefix, std::int64_t dim,
                     std::int64_t heads);
  Matrix forward(const Matrix& x) const;

 private:
  std::int64_t heads_ = 1;
  Linear in_proj_, out_proj_;
};

}  // namespace hdc::model
