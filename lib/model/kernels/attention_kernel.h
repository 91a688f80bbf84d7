// Fused scaled dot-product attention over small groups of rows (Swin's 7x7 windows, the
// bottleneck's few hundred tokens): for each head and group, q k^T, bias, mask, softmax and the
// product with v in one pass whose scores stay in L1. With head widths of 8-32 the batched
// oneDNN products and a separate softmax spent most of their time on call overhead and memory
// traffic (7 GFLOP/s); this runs each (head, group) on one thread, in a fixed order, so results
// do not depend on the thread count.
#pragma once

#include <cstdint>

namespace hdc::model {

// Groups larger than this go to the batched oneDNN kernel (kernels/onednn.h).
inline constexpr std::int64_t kFusedAttentionMaxGroup = 1024;

// Head widths 8, 16, 32 and 64, groups up to kFusedAttentionMaxGroup rows.
bool fused_attention_supports(std::int64_t channels, std::int64_t heads, std::int64_t group);

// softmax(scale q k^T + bias + mask) v; qkv (rows, 3C) holds [q | k | v], head h in columns
// [h*d, (h+1)*d) of each; bias (heads, group, group) or nullptr; mask (rows/group, group, group)
// or nullptr; out (rows, C).
void fused_attention(const float* qkv, std::int64_t rows, std::int64_t channels, std::int64_t heads,
                     std::int64_t group, float scale, const float* bias, const float* mask,
                     float* out);

}  // namespace hdc::model
