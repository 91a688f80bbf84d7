#include "engine/attention.h"

#include <cmath>

#include "kernels/attention_kernel.h"
#include "kernels/onednn.h"
#include "model/error.h"
#include "model/forward_stats.h"

namespace hdc::model {

Matrix attend(const Matrix& qkv, std::int64_t heads, std::int64_t group,
              std::span<const float> bias, std::span<const float> mask) {
  const std::int64_t rows = qkv.rows(), c = qkv.cols() / 3;
  if (heads < 1 || group < 1 || qkv.cols() != 3 * c || c % heads || rows % group)
    throw ModelError("attention: qkv " + std::to_string(rows) + "x" + std::to_string(qkv.cols()) +
                     " does not split into " + std::to_string(heads) + " heads of groups of " +
                     std::to_string(group));
  const std::int64_t groups = rows / group, d = c / heads;
  if (!bias.empty() && static_cast<std::int64_t>(bias.size()) != heads * group * group)
    throw ModelError("attention: relative position bias has " + std::to_string(bias.size()) +
                     " values, expected " + std::to_string(heads * group * group));
  if (!mask.empty() && static_cast<std::int64_t>(mask.size()) != groups * group * group)
    throw ModelError("attention: mask has " + std::to_string(mask.size()) + " values, expected " +
                     std::to_string(groups * group * group));
  const LayerTimer timer("attention", 4.0 * static_cast<double>(rows) * group * c);
  Matrix out(rows, c);
  if (rows == 0) return out;
  const float scale = 1.0f / std::sqrt(static_cast<float>(d));
  if (fused_attention_supports(c, heads, group)) {
    fused_attention(qkv.data(), rows, c, heads, group, scale, bias.empty() ? nullptr : bias.data(),
                    mask.empty() ? nullptr : mask.data(), out.data());
    return out;
  }
  // One kernel for every call: it keeps a compiled plan per shape (thread-safe).
  static const onednn::Attention kernel;
  kernel.run(qkv.data(), rows, c, heads, group, scale, bias.empty() ? nullptr : bias.data(),
             mask.empty() ? nullptr : mask.data(), out.data());
  return out;
}

std::vector<std::int64_t> relative_position_index(std::int64_t window) {
  const std::int64_t n = window * window, span = 2 * window - 1;
  std::vector<std::int64_t> index(static_cast<std::size_t>(n * n));
  for (std::int64_t i = 0; i < n; ++i)
    for (std::int64_t j = 0; j < n; ++j) {
      const std::int64_t dy = i / window - j / window + window - 1;
      const std::int64_t dx = i % window - j % window + window - 1;
      index[static_cast<std::size_t>(i * n + j)] = dy * span + dx;
    }
  return index;
}

WindowAttention::WindowAttention(WeightSource& w, const std::string& prefix, std::int64_t dim,
                                 std::int64_t heads, std::int64_t window)
    : heads_(heads), tokens_(window * window) {
  const std::int64_t span = 2 * window - 1;
  Tensor table = w.take(prefix + ".relative_position_bias_table", {span * span, heads});
  qkv_ = Linear::load(w, prefix + ".qkv", dim, 3 * dim, true);
  proj_ = Linear::load(w, prefix + ".proj", dim, dim, true);
  const std::vector<std::int64_t> index = relative_position_index(window);
  bias_.resize(static_cast<std::size_t>(heads * tokens_ * tokens_));
  for (std::int64_t h = 0; h < heads; ++h)
    for (std::int64_t ij = 0; ij < tokens_ * tokens_; ++ij)
      bias_[static_cast<std::size_t>(h * tokens_ * tokens_ + ij)] =
          table[index[static_cast<std::size_t>(ij)] * heads + h];
}

Matrix WindowAttention::forward(const Matrix& windows, std::span<const float> mask) const {
  return proj_.forward(attend(qkv_.forward(windows), heads_, tokens_, bias_, mask));
}

MultiHeadAttention::MultiHeadAttention(WeightSource& w, const std::string& prefix, std::int64_t dim,
                                       std::int64_t heads)
    : heads_(heads) {
  Tensor in_w = w.take(prefix + ".in_proj_weight", {3 * dim, dim});
  std::vector<float> in_b = w.take(prefix + ".in_proj_bias", {3 * dim}).to_vector();
  in_proj_ = Linear(in_w, std::move(in_b));
  out_proj_ = Linear::load(w, prefix + ".out_proj", dim, dim, true);
}

Matrix MultiHeadAttention::forward(const Matrix& x) const {
  return out_proj_.forward(attend(in_proj_.forward(x), heads_, x.rows(), {}, {}));
}

}  // namespace hdc::model
