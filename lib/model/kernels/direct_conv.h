// Hand-written direct convolutions for two shapes oneDNN runs slowly, NCHW in and out, over a
// range of output channels or rows (the caller splits the work over threads). AVX2 and baseline
// clones are picked at load time.
#pragma once

#include <cstdint>

namespace hdc::model::onednn::detail {

// Grouped convolution with few input channels per group, stride 1, no padding (PixelAttention's
// 7x7 over a reflect-padded map): oneDNN has no fast kernel for it (its gemm fallback runs at
// ~1 GFLOP/s), a direct loop over output rows vectorises well. Output channels [o_begin, o_end).
void grouped_direct_rows(const float* src, std::int64_t h, std::int64_t w, const float* weight,
                         const float* bias, std::int64_t g_in, std::int64_t g_out, std::int64_t k,
                         std::int64_t o_begin, std::int64_t o_end, float* dst);

// Stride-1 zero-padded convolution with very few output channels (the depth head's 64 -> 1
// 3x3): oneDNN's kernels block over output channels and run it at ~13 GFLOP/s after a full
// reorder of the input; a direct loop over output rows reads the planar input once per tap.
// Output rows [y_begin, y_end).
void few_outputs_rows(const float* src, std::int64_t in, std::int64_t h, std::int64_t w,
                      const float* weight, const float* bias, std::int64_t out, std::int64_t k,
                      std::int64_t pad, std::int64_t y_begin, std::int64_t y_end, float* dst);

}  // namespace hdc::model::onednn::detail
